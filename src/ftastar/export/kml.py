"""KML 2.2 export: one Folder per leg (the path as a LineString, the waypoints as placemarks)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from .track import ExportTrack

KML_NS = "http://www.opengis.net/kml/2.2"


def _coord(lon: float, lat: float, depth: float) -> str:
    return f"{float(lon):.9f},{float(lat):.9f},{-float(depth):.4f}"


def kml_text(track: ExportTrack) -> str:
    """The track as a KML document.

    Altitudes are ``-depth`` (metres, negative below the sea surface) with
    ``altitudeMode absolute``; coordinates are ``lon,lat,alt`` (KML's order).  Each
    leg is a ``Folder`` holding a ``LineString`` placemark of every sample and one
    ``Point`` placemark per waypoint (its name the waypoint number, its description
    depth, time and bearing).
    """
    lat, lon, depth = track.latlon("KML (.kml)")
    brg = track.bearing_deg()
    ET.register_namespace("", KML_NS)
    q = f"{{{KML_NS}}}"
    root = ET.Element(q + "kml")
    doc = ET.SubElement(root, q + "Document")
    ET.SubElement(doc, q + "name").text = track.name
    ET.SubElement(doc, q + "description").text = (
        "ftastar export; altitude = -depth below the sea surface (m), altitudeMode absolute")
    n_wp = 0
    for k, nm, idx in track.legs():
        folder = ET.SubElement(doc, q + "Folder")
        ET.SubElement(folder, q + "name").text = nm
        ET.SubElement(folder, q + "description").text = f"leg {k}"
        pm = ET.SubElement(folder, q + "Placemark")
        ET.SubElement(pm, q + "name").text = f"{nm} ({track.kind})"
        ls = ET.SubElement(pm, q + "LineString")
        ET.SubElement(ls, q + "altitudeMode").text = "absolute"
        ET.SubElement(ls, q + "coordinates").text = " ".join(_coord(lon[i], lat[i], depth[i]) for i in idx)
        for i in idx[track.waypoint[idx]]:
            wp = ET.SubElement(folder, q + "Placemark")
            ET.SubElement(wp, q + "name").text = f"WP{n_wp}"
            ET.SubElement(wp, q + "description").text = (
                f"depth {depth[i]:.2f} m, t {track.t_s[i]:.1f} s, bearing {brg[i]:.1f} deg")
            pt = ET.SubElement(wp, q + "Point")
            ET.SubElement(pt, q + "altitudeMode").text = "absolute"
            ET.SubElement(pt, q + "coordinates").text = _coord(lon[i], lat[i], depth[i])
            n_wp += 1
    ET.indent(root, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
