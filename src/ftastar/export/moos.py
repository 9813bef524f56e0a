"""MOOS-IvP export: one ``BHV_Waypoint`` behaviour block per leg, points in the local x, y of the frame's datum."""

from __future__ import annotations

import numpy as np

from .track import ExportTrack, one_line


def moos_text(track: ExportTrack, capture_radius_m: float = 2.0, slip_radius_m: float = 8.0,
              lead_m: float = 8.0) -> str:
    """The track as a pHelmIvP behaviour file (``.bhv``).

    ``points = x1,y1:x2,y2:...`` are the local east/north metres (2 decimals) of every
    sample of the leg, in ftastar's local frame; with a geographic frame the header
    names its origin as ``LatOrigin``/``LongOrigin`` for the MOOS community (MOOS's
    own geodesy then maps them within ~0.1 % of the distance from the origin; see
    docs/exports.md).  ``BHV_Waypoint`` is horizontal: the depth profile is given
    in the comments only (min/max per leg); fly it with a depth behaviour or use the CSV.
    ``speed`` is the leg's median speed (m/s).  Works without a geographic frame.
    """
    lines = [f"// ftastar export: {one_line(track.name)} ({track.kind})",
             "// points: local x east, y north (m) of ftastar's frame (docs/frames.md)"]
    if track.frame is not None:
        lat0, lon0 = track.frame.origin_latlon
        lines += [f"// datum (x = y = 0): LatOrigin = {lat0:.9f}, LongOrigin = {lon0:.9f}",
                  f"// depth = {track.frame.surface_z_m:g} - z (m, positive down)"]
    else:
        lines += ["// no geographic datum: the world has none (local metres only)"]
    for k, nm, idx in track.legs():
        P = track.xyz[idx]
        pts = ":".join(f"{x:.2f},{y:.2f}" for x, y in P[:, :2])
        zinfo = f"z {P[:, 2].min():.2f}..{P[:, 2].max():.2f} m"
        if track.frame is not None:
            d = track.frame.surface_z_m - P[:, 2]
            zinfo = f"depth {d.min():.2f}..{d.max():.2f} m"
        safe = "".join(c if c.isalnum() else "_" for c in nm)
        lines += ["", f"// leg {k} {one_line(nm)}: {len(idx)} points, {zinfo}",
                  "Behavior = BHV_Waypoint", "{",
                  f"  name           = ftastar_{k}_{safe}",
                  "  pwt            = 100",
                  "  condition      = DEPLOY = true",
                  f"  endflag        = FTASTAR_LEG_{k}_DONE = true",
                  f"  speed          = {float(np.median(track.speed_m_s[idx])):.3f}",
                  f"  capture_radius = {capture_radius_m:g}",
                  f"  slip_radius    = {slip_radius_m:g}",
                  f"  lead           = {lead_m:g}",
                  f"  points         = {pts}",
                  "}"]
    return "\n".join(lines) + "\n"
