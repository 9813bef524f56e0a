"""Exports of planned and flown paths to the formats AUV and GIS software read (docs/exports.md).

:func:`write_exports` writes an :class:`ExportTrack` to every path given, the format
chosen by the file extension (:data:`EXPORT_FORMATS`); every file goes through
:func:`ftastar.outputs.atomic_path`.  :func:`track_of_plan` and :func:`track_of_flight`
build the track of a plan or a flight; missions build multi-leg tracks themselves.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Sequence
from pathlib import Path

from ..errors import InputError
from ..outputs import check_output_file, write_text
from ..world.frames import NO_FRAME_HINT, LocalFrame
from .track import ExportTrack, track_of_flight, track_of_plan

__all__ = ["EXPORT_FORMATS", "GEO_EXTENSIONS", "ExportTrack", "check_export_frame", "check_export_paths",
           "check_export_tolerance",
           "export_path_for", "track_of_flight", "track_of_plan", "write_exports"]

#: extension -> what the file is (docs/exports.md)
EXPORT_FORMATS: dict[str, str] = {
    ".csv": "CSV, one row per sample: lat, lon, depth, x, y, z, bearing, pitch, speed, leg, time, waypoint",
    ".geojson": "GeoJSON (RFC 7946): a LineString per leg and a Point per waypoint, [lon, lat, -depth]",
    ".kml": "KML 2.2: a Folder per leg, the path and waypoint placemarks, altitude -depth (absolute)",
    ".gpx": "GPX 1.1: the waypoints as a route (rtept), every sample as a track (trkpt), ele -depth",
    ".plan": "QGroundControl plan: ArduSub MAV_CMD_NAV_WAYPOINT items, altitude -depth (relative to the surface)",
    ".bhv": "MOOS-IvP behaviour file: a BHV_Waypoint block per leg, points = x,y:... in local metres",
    ".yaml": "ROS 2 nav_msgs/msg/Path as YAML (frame_id map, local ENU, quaternions from heading and pitch)",
}
#: the formats that need a geographic frame (a scenario 'datum:' or a geographic terrain)
GEO_EXTENSIONS: tuple[str, ...] = (".geojson", ".kml", ".gpx", ".plan")

#: extension -> (module of this package, function rendering an ExportTrack as text); imported when
#: used, so a command that only checks its --export options does not load xml and the rest
_WRITERS: dict[str, tuple[str, str]] = {
    ".csv": ("csvgeo", "csv_text"), ".geojson": ("csvgeo", "geojson_text"), ".kml": ("kml", "kml_text"),
    ".gpx": ("gpx", "gpx_text"), ".plan": ("qgc", "qgc_text"), ".bhv": ("moos", "moos_text"),
    ".yaml": ("ros", "ros_text"),
}
OPTION = "--export"


def _ext(path: str | os.PathLike, option: str = OPTION) -> str:
    ext = Path(path).suffix.lower()
    if ext == ".yml":
        ext = ".yaml"
    if ext not in EXPORT_FORMATS:
        allowed = ", ".join(EXPORT_FORMATS) + " (.yml for .yaml)"
        raise InputError(option, f"{str(path)!r}: unknown export format {Path(path).suffix or '(no extension)'!r}; "
                                 f"the extension picks the format, one of {allowed}")
    return ext


def check_export_paths(paths: Sequence[str | os.PathLike] | None, option: str = OPTION) -> list[Path]:
    """Check export destinations before any work: a known extension, a writable file in an existing directory.

    Raises
    ------
    InputError
        Naming ``option``: an unknown extension (the message lists the allowed ones), a
        missing or unwritable directory, a path that is a directory, a path given twice.
    """
    out: list[Path] = []
    for p in paths or []:
        _ext(p, option)
        q = check_output_file(p, option)
        parent = q.parent if str(q.parent) else Path(".")
        if not parent.is_dir():
            raise InputError(option, f"{str(q)!r}: the directory {str(parent)!r} does not exist; create it first")
        if q.resolve() in {o.resolve() for o in out}:
            raise InputError(option, f"{str(q)!r} is given twice")
        out.append(q)
    return out


def check_export_frame(paths: Sequence[str | os.PathLike] | None, frame: LocalFrame | None,
                       option: str = OPTION) -> None:
    """Raise InputError naming ``option`` when a lat/lon format is asked for a world without a geographic frame."""
    if frame is not None:
        return
    geo = [str(p) for p in paths or [] if _ext(p, option) in GEO_EXTENSIONS]
    if geo:
        raise InputError(option, f"{', '.join(geo)}: {', '.join(sorted({Path(g).suffix for g in geo}))} needs "
                                 f"latitude and longitude, but {NO_FRAME_HINT} (.csv, .bhv and .yaml work in local metres)")


def export_path_for(path: str | os.PathLike, tag: str | None) -> Path:
    """``path`` with ``.TAG`` inserted before the extension (``trip.gpx`` -> ``trip.astar.gpx``); unchanged for None.

    Characters other than letters, digits, ``-`` and ``_`` in the tag become ``_``
    (``ompl-kino:RRT`` -> ``ompl-kino_RRT``).
    """
    p = Path(path)
    if not tag:
        return p
    safe = "".join(c if (c.isalnum() or c in "-_") else "_" for c in tag)
    return p.with_name(f"{p.stem}.{safe}{p.suffix}")


def _render(ext: str, track: ExportTrack) -> str:
    module, name = _WRITERS[ext]
    return str(getattr(importlib.import_module(f"{__name__}.{module}"), name)(track))


def check_export_tolerance(tolerance_m: float | None, paths: Sequence[str | os.PathLike] | None,
                           option: str = "--export-tolerance") -> float | None:
    """Check a simplification tolerance (metres): None, or finite and > 0, and only with exports."""
    if tolerance_m is None:
        return None
    t = float(tolerance_m)
    if not (t > 0.0 and t < float("inf")):
        raise InputError(option, f"must be a finite number of metres > 0 (got {tolerance_m!r})")
    if not paths:
        raise InputError(option, "simplifies what --export writes; give --export FILE too")
    return t


def write_exports(paths: Sequence[str | os.PathLike], track: ExportTrack, option: str = OPTION,
                  tolerance_m: float | None = None) -> list[str]:
    """Write ``track`` to every path, the format by extension; return the files written.

    Each file is rendered completely, then written through :func:`ftastar.outputs.atomic_path`
    (no half-written file on failure).  All formats are rendered before the first file is
    written, so a lat/lon format without a frame fails before anything is written.

    Parameters
    ----------
    paths : sequence of path-like
        Destinations; the extension picks the format (:data:`EXPORT_FORMATS`).
    track : ExportTrack
        What to write.
    option : str
        The option named in error messages.
    tolerance_m : float, optional
        Write the track simplified to this tolerance, metres (:meth:`ExportTrack.simplified`);
        None: every sample.

    Raises
    ------
    InputError
        Unknown extension, a lat/lon format without a frame, an unwritable destination.
    """
    check_export_frame(paths, track.frame, option)
    if tolerance_m is not None:
        track = track.simplified(tolerance_m)
    texts = [(Path(p), _render(_ext(p, option), track)) for p in paths]
    return [str(write_text(p, text, option)) for p, text in texts]
