"""GPX 1.1 export: the waypoints as a route (``rte``/``rtept``), every sample as a track (``trk``/``trkpt``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from .track import ExportTrack

GPX_NS = "http://www.topografix.com/GPX/1/1"
#: Namespace of ftastar's GPX extension elements (``depth_m``, ``t_s``, ``speed_m_s``, ``bearing_deg``).
FTASTAR_GPX_NS = "urn:ftastar:gpx:1"


def _pt(parent: ET.Element, tag: str, lat: float, lon: float, depth: float, t: float, v: float, b: float,
        name: str | None = None) -> None:
    q, x = f"{{{GPX_NS}}}", f"{{{FTASTAR_GPX_NS}}}"
    e = ET.SubElement(parent, q + tag, lat=f"{lat:.9f}", lon=f"{lon:.9f}")
    ET.SubElement(e, q + "ele").text = f"{-depth:.4f}"
    if name is not None:
        ET.SubElement(e, q + "name").text = name
    ext = ET.SubElement(e, q + "extensions")
    ET.SubElement(ext, x + "depth_m").text = f"{depth:.4f}"
    ET.SubElement(ext, x + "t_s").text = f"{t:.3f}"
    ET.SubElement(ext, x + "speed_m_s").text = f"{v:.4f}"
    ET.SubElement(ext, x + "bearing_deg").text = f"{b:.3f}"


def gpx_text(track: ExportTrack) -> str:
    """The track as GPX 1.1.

    ``rte`` holds the waypoints (``rtept``), ``trk`` one ``trkseg`` per leg with
    every sample (``trkpt``).  ``<ele>`` is ``-depth`` (metres, negative below the
    sea surface); the extension elements (namespace :data:`FTASTAR_GPX_NS`) repeat
    the depth (positive down) and give the time after departure, speed and compass
    bearing.  No ``<time>``: the plan has no absolute clock.
    """
    lat, lon, depth = track.latlon("GPX (.gpx)")
    brg = track.bearing_deg()
    ET.register_namespace("", GPX_NS)
    ET.register_namespace("ftastar", FTASTAR_GPX_NS)
    q = f"{{{GPX_NS}}}"
    root = ET.Element(q + "gpx", version="1.1", creator="ftastar")
    meta = ET.SubElement(root, q + "metadata")
    ET.SubElement(meta, q + "name").text = track.name
    ET.SubElement(meta, q + "desc").text = "ftastar export; ele = -depth below the sea surface (m)"
    rte = ET.SubElement(root, q + "rte")
    ET.SubElement(rte, q + "name").text = f"{track.name} waypoints"
    for n_wp, i in enumerate(np.flatnonzero(track.waypoint)):
        _pt(rte, "rtept", lat[i], lon[i], depth[i], track.t_s[i], track.speed_m_s[i], brg[i], f"WP{n_wp}")
    trk = ET.SubElement(root, q + "trk")
    ET.SubElement(trk, q + "name").text = track.name
    for _k, _nm, idx in track.legs():
        seg = ET.SubElement(trk, q + "trkseg")
        for i in idx:
            _pt(seg, "trkpt", lat[i], lon[i], depth[i], track.t_s[i], track.speed_m_s[i], brg[i])
    ET.indent(root, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
