"""ROS 2 export: a ``nav_msgs/msg/Path`` as YAML (header, stamped poses with quaternions)."""

from __future__ import annotations

import math

import numpy as np

from .track import ExportTrack, one_line

#: ``header.frame_id`` of the exported path: ftastar's local ENU frame (REP 103's ``map`` convention).
ROS_FRAME_ID = "map"


def heading_pitch_quaternion(heading_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions ``(x, y, z, w)`` of yaw ``heading`` (from +x ccw) and ``pitch`` (+ climbing).

    ROS body axes are x forward, y left, z up (REP 103), so a climb is a *negative*
    rotation about y: ``q = Rz(heading) * Ry(-pitch)``, no roll.
    """
    cy, sy = np.cos(0.5 * heading_rad), np.sin(0.5 * heading_rad)
    cp, sp = np.cos(-0.5 * pitch_rad), np.sin(-0.5 * pitch_rad)
    return np.column_stack([-sy * sp, cy * sp, sy * cp, cy * cp])


def _stamp(t: float) -> str:
    sec = math.floor(t)
    return f"{{sec: {sec}, nanosec: {min(int(round((t - sec) * 1e9)), 999_999_999)}}}"


def ros_text(track: ExportTrack) -> str:
    """The track as the YAML of a ``nav_msgs/msg/Path`` (``ros2 topic pub`` / ``rosidl`` field names).

    ``header.frame_id`` is :data:`ROS_FRAME_ID`; positions are local ENU metres, stamps
    the time after departure (s, ns).  The datum (when there is one) and the legs are
    given as comments, so the document holds only the message's fields.  Works
    without a geographic frame.
    """
    q = heading_pitch_quaternion(track.heading_rad, track.pitch_rad)
    out = [f"# ftastar export: {one_line(track.name)} ({track.kind}); nav_msgs/msg/Path",
           "# frame: local ENU (x east, y north, z up), metres; stamps: seconds after departure"]
    if track.frame is not None:
        lat0, lon0 = track.frame.origin_latlon
        out.append(f"# datum (x = y = 0): lat {lat0:.9f}, lon {lon0:.9f}; depth = {track.frame.surface_z_m:g} - z")
    for k, nm, idx in track.legs():
        out.append(f"# leg {k} {one_line(nm)}: poses {int(idx[0])}..{int(idx[-1])}")
    wps = np.flatnonzero(track.waypoint)
    out.append("# waypoints at poses: " + " ".join(str(int(i)) for i in wps))
    out += ["header:", f"  frame_id: {ROS_FRAME_ID}", "  stamp: {sec: 0, nanosec: 0}", "poses:"]
    for i in range(len(track)):
        x, y, z = track.xyz[i]
        qx, qy, qz, qw = q[i]
        out += [f"  - header: {{frame_id: {ROS_FRAME_ID}, stamp: {_stamp(float(track.t_s[i]))}}}",
                "    pose:",
                f"      position: {{x: {x:.4f}, y: {y:.4f}, z: {z:.4f}}}",
                f"      orientation: {{x: {qx:.9f}, y: {qy:.9f}, z: {qz:.9f}, w: {qw:.9f}}}"]
    if not len(track):
        out[-1] = "poses: []"
    return "\n".join(out) + "\n"
