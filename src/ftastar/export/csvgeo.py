"""CSV and GeoJSON (RFC 7946) exports of an :class:`~ftastar.export.track.ExportTrack`."""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from .track import ExportTrack

#: CSV columns, in order (docs/exports.md).  lat/lon/depth_m are empty without a geographic frame.
CSV_COLUMNS = ("lat", "lon", "depth_m", "x_m", "y_m", "z_m", "heading_bearing_deg", "pitch_deg", "speed_m_s",
               "leg", "leg_name", "t_s", "waypoint")


def csv_text(track: ExportTrack) -> str:
    """One row per sample in :data:`CSV_COLUMNS` order, a header row first.

    Works without a geographic frame (``lat``, ``lon``, ``depth_m`` left empty, the
    bearing from the frame's +y axis).
    """
    n = len(track)
    names = []
    for nm in track.leg_names:  # quoted as the csv module would (a name may hold a comma or a quote)
        b = io.StringIO()
        csv.writer(b, lineterminator="").writerow([nm])
        names.append(b.getvalue())
    geo = track.frame is not None
    lat, lon, depth = track.latlon("CSV") if geo else (np.zeros(n), np.zeros(n), np.zeros(n))
    rest = "%.4f,%.4f,%.4f,%.3f,%.3f,%.4f,%d,%s,%.3f,%d"
    fmt = ("%.9f,%.9f,%.4f," if geo else ",,,") + rest
    cols = ([lat, lon, depth] if geo else []) + [track.xyz[:, 0], track.xyz[:, 1], track.xyz[:, 2], track.bearing_deg(),
                                                 np.degrees(track.pitch_rad), track.speed_m_s]
    rows = zip(*[c.tolist() for c in cols], track.leg.tolist(), [names[k] for k in track.leg.tolist()],
               track.t_s.tolist(), track.waypoint.astype(int).tolist(), strict=True)
    return ",".join(CSV_COLUMNS) + "\n" + "".join(fmt % r + "\n" for r in rows)


def _pos(lon: float, lat: float, depth: float) -> list[float]:
    return [round(float(lon), 9), round(float(lat), 9), round(-float(depth), 4)]


def geojson_obj(track: ExportTrack) -> dict:
    """An RFC 7946 FeatureCollection: one LineString per leg, one Point per waypoint.

    Positions are ``[longitude, latitude, altitude]`` (the RFC's order) with
    ``altitude = -depth`` (metres, relative to the sea surface); every feature also
    carries ``depth_m`` as a property (per vertex for the LineStrings).
    """
    lat, lon, depth = track.latlon("GeoJSON (.geojson)")
    brg = track.bearing_deg()
    feats: list[dict] = []
    for k, nm, idx in track.legs():
        feats.append({"type": "Feature",
                      "geometry": {"type": "LineString", "coordinates": [_pos(lon[i], lat[i], depth[i]) for i in idx]},
                      "properties": {"kind": "path", "name": track.name, "leg": k, "leg_name": nm,
                                     "track": track.kind,
                                     "depth_m": [round(float(depth[i]), 4) for i in idx],
                                     "t_s": [round(float(track.t_s[i]), 3) for i in idx],
                                     "speed_m_s": [round(float(track.speed_m_s[i]), 4) for i in idx]}})
    for n_wp, i in enumerate(np.flatnonzero(track.waypoint)):
        feats.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": _pos(lon[i], lat[i], depth[i])},
                      "properties": {"kind": "waypoint", "index": n_wp, "sample": int(i), "leg": int(track.leg[i]),
                                     "leg_name": track.leg_names[track.leg[i]], "depth_m": round(float(depth[i]), 4),
                                     "t_s": round(float(track.t_s[i]), 3),
                                     "heading_bearing_deg": round(float(brg[i]), 3)}})
    return {"type": "FeatureCollection", "name": track.name, "features": feats}


def geojson_text(track: ExportTrack) -> str:
    """:func:`geojson_obj` as JSON text."""
    return json.dumps(geojson_obj(track), allow_nan=False, separators=(",", ":")) + "\n"
