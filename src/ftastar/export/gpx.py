"""GPX 1.1 export: the waypoints as a route (``rte``/``rtept``), every sample as a track (``trk``/``trkpt``)."""

from __future__ import annotations

from xml.sax.saxutils import escape

import numpy as np

from .track import ExportTrack

GPX_NS = "http://www.topografix.com/GPX/1/1"
#: Namespace of ftastar's GPX extension elements (``depth_m``, ``t_s``, ``speed_m_s``, ``bearing_deg``).
FTASTAR_GPX_NS = "urn:ftastar:gpx:1"

_PT = ('{ind}<{tag} lat="{lat:.9f}" lon="{lon:.9f}">\n{ind} <ele>{ele:.4f}</ele>\n{name}'
       '{ind} <extensions><ftastar:depth_m>{d:.4f}</ftastar:depth_m><ftastar:t_s>{t:.3f}</ftastar:t_s>'
       '<ftastar:speed_m_s>{v:.4f}</ftastar:speed_m_s><ftastar:bearing_deg>{b:.3f}</ftastar:bearing_deg>'
       '</extensions>\n{ind}</{tag}>')


def _points(track: ExportTrack, idx: np.ndarray, tag: str, ind: str, lat, lon, depth, brg, names=None) -> list[str]:
    t, v = track.t_s, track.speed_m_s
    return [_PT.format(ind=ind, tag=tag, lat=lat[i], lon=lon[i], ele=-depth[i], d=depth[i], t=t[i], v=v[i], b=brg[i],
                       name="" if names is None else f"{ind} <name>{names[k]}</name>\n")
            for k, i in enumerate(idx)]


def gpx_text(track: ExportTrack) -> str:
    """The track as GPX 1.1.

    ``rte`` holds the waypoints (``rtept``, named ``WP0``, ...), ``trk`` one ``trkseg``
    per leg with every sample (``trkpt``).  ``<ele>`` is ``-depth`` (metres, negative
    below the sea surface); the extension elements (namespace :data:`FTASTAR_GPX_NS`)
    repeat the depth (positive down) and give the time after departure, speed and
    compass bearing.  No ``<time>``: the plan has no absolute clock.
    """
    lat, lon, depth = track.latlon("GPX (.gpx)")
    brg = track.bearing_deg()
    name = escape(track.name)
    wps = np.flatnonzero(track.waypoint)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<gpx xmlns="{GPX_NS}" xmlns:ftastar="{FTASTAR_GPX_NS}" version="1.1" creator="ftastar">',
           " <metadata>", f"  <name>{name}</name>",
           "  <desc>ftastar export; ele = -depth below the sea surface (m)</desc>", " </metadata>",
           " <rte>", f"  <name>{name} waypoints</name>",
           *_points(track, wps, "rtept", "  ", lat, lon, depth, brg, [f"WP{k}" for k in range(len(wps))]),
           " </rte>", " <trk>", f"  <name>{name}</name>"]
    for _k, _nm, idx in track.legs():
        out += ["  <trkseg>", *_points(track, idx, "trkpt", "   ", lat, lon, depth, brg), "  </trkseg>"]
    out += [" </trk>", "</gpx>"]
    return "\n".join(out) + "\n"
