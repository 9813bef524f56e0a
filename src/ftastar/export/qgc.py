"""QGroundControl ``.plan`` export: an ArduSub mission of MAV_CMD_NAV_WAYPOINT items."""

from __future__ import annotations

import json

import numpy as np

from .track import ExportTrack

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_TYPE_SUBMARINE = 12


def qgc_obj(track: ExportTrack) -> dict:
    """A QGroundControl plan (``fileType: Plan``, mission version 2) for ArduSub.

    One ``SimpleItem`` ``MAV_CMD_NAV_WAYPOINT`` per sample (every sample: the autopilot
    flies straight between items, so the smoothed curve needs them all), frame
    ``MAV_FRAME_GLOBAL_RELATIVE_ALT`` with the home on the sea surface above the start,
    so ``Altitude = -depth`` (metres).  A ``MAV_CMD_DO_CHANGE_SPEED`` item (ground speed)
    precedes the first waypoint and every change of the planned speed (plans only; a flight's speed varies
    per sample and is not commanded).  ``params`` are
    ``[hold s, acceptance radius m, pass radius m, yaw (null: unchanged), lat, lon, alt]``.
    """
    lat, lon, depth = track.latlon("QGroundControl (.plan)")
    items: list[dict] = []
    last_speed = None
    for i in range(len(track)):
        v = round(float(track.speed_m_s[i]), 3)
        if track.kind == "plan" and v != last_speed:
            items.append({"autoContinue": True, "command": MAV_CMD_DO_CHANGE_SPEED, "doJumpId": len(items) + 1,
                          "frame": MAV_FRAME_MISSION, "params": [1, v, -1, 0, 0, 0, 0], "type": "SimpleItem"})
            last_speed = v
        alt = round(-float(depth[i]), 3)
        items.append({"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1, "autoContinue": True,
                      "command": MAV_CMD_NAV_WAYPOINT, "doJumpId": len(items) + 1,
                      "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                      "params": [0, 0, 0, None, round(float(lat[i]), 9), round(float(lon[i]), 9), alt],
                      "type": "SimpleItem"})
    home = [round(float(lat[0]), 9), round(float(lon[0]), 9), 0] if len(track) else [0, 0, 0]
    speed = float(np.median(track.speed_m_s)) if len(track) else 0.0
    return {"fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "rallyPoints": {"points": [], "version": 2},
            "mission": {"version": 2, "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA, "vehicleType": MAV_TYPE_SUBMARINE,
                        "cruiseSpeed": round(speed, 3), "hoverSpeed": round(speed, 3),
                        "plannedHomePosition": home, "items": items}}


def qgc_text(track: ExportTrack) -> str:
    """:func:`qgc_obj` as JSON: indented, one mission item per line (a long path has many)."""
    obj = qgc_obj(track)
    items = obj["mission"]["items"]
    obj["mission"]["items"] = "@ITEMS@"
    head = json.dumps(obj, indent=1, allow_nan=False)
    body = ",\n".join("   " + json.dumps(it, allow_nan=False) for it in items)
    return head.replace('"@ITEMS@"', "[\n" + body + "\n  ]" if items else "[]") + "\n"
