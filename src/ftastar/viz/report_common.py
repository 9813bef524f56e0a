"""What every part of the HTML report shares: limits, colours, escaping, decimation, per-path data."""

from __future__ import annotations

import html
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..world.obstacles import CYLINDER_SEGMENTS as CYLINDER_SEGMENTS  # re-exported: mesh resolution
from ..world.obstacles import SPHERE_SEGMENTS as SPHERE_SEGMENTS

#: Most points drawn per path, flown trajectory or 2D line (corners are kept first).
MAX_PATH_POINTS = 3000
#: Voxel maps are pooled (any blocked) to at most this many cells per axis...
VOXEL_MESH_MAX_CELLS = 96
#: ...and coarser still until the exposed-face mesh has at most this many quads.
VOXEL_MESH_MAX_FACES = 40_000
#: The safety-field layer samples the reference field on at most this many points per axis.
FIELD_MAX_CELLS = 40
#: Field values drawn as isosurfaces (the unit field: about 1 at obstacle surfaces).
FIELD_LEVELS = (0.25, 1.0)
#: Terrain surfaces are decimated to at most this many cells per axis.
TERRAIN_MAX_CELLS = 150

OBSTACLE_COLOUR = "#7f9fb0"
_FALLBACK_COLOURS = ("#2ca02c", "#17becf", "#9edae5", "#aec7e8", "#ffbb78", "#98df8a", "#c5b0d5", "#c49c94")
PLOTLY_CONFIG = {"displaylogo": False, "responsive": True, "scrollZoom": True,
                  "toImageButtonOptions": {"format": "png", "scale": 2}}


def esc(s: Any) -> str:
    """Escape text for HTML (element content and attribute values)."""
    return html.escape(str(s), quote=True)


def pesc(s: Any) -> str:
    """Escape text shown by plotly (trace names, titles, hover templates).

    Plotly renders a few HTML-like tags in its text and decodes ``&lt;``/``&gt;``/``&amp;``,
    so escaping those three shows the literal text and lets no markup through.
    """
    return html.escape(str(s), quote=False)


def colour_of(name: str, i: int) -> str:
    from .scene import PLANNER_COLOURS

    return PLANNER_COLOURS.get(name, _FALLBACK_COLOURS[i % len(_FALLBACK_COLOURS)])


def decimate(n: int, max_points: int, keep: np.ndarray | None = None) -> np.ndarray:
    """Indices of at most ``max_points`` of ``n`` samples: the ends, ``keep`` (if it fits), then uniform."""
    if n <= max_points:
        return np.arange(n)
    must = np.array([0, n - 1])
    if keep is not None and len(keep):
        k = np.asarray(keep, dtype=np.int64)
        if len(k) > max_points // 2:
            k = k[np.round(np.linspace(0, len(k) - 1, max_points // 2)).astype(np.int64)]
        must = np.union1d(must, k)
    fill = np.round(np.linspace(0, n - 1, max(max_points - len(must), 2))).astype(np.int64)
    idx = np.union1d(must, fill)
    if len(idx) > max_points:  # overlaps are rare; drop surplus filler points evenly
        extra = np.setdiff1d(idx, must)
        drop = extra[np.round(np.linspace(0, len(extra) - 1, len(idx) - max_points)).astype(np.int64)]
        idx = np.setdiff1d(idx, drop)
    return idx


def corner_samples(S: np.ndarray, min_turn_deg: float = 5.0) -> np.ndarray:
    """Indices of samples where the path turns by more than ``min_turn_deg``."""
    if len(S) < 3:
        return np.zeros(0, dtype=np.int64)
    d = np.diff(S, axis=0)
    n = np.linalg.norm(d, axis=1)
    n[n == 0] = 1.0
    u = d / n[:, None]
    c = np.clip((u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)
    return np.flatnonzero(c < math.cos(math.radians(min_turn_deg))) + 1


def arc_length(S: np.ndarray) -> np.ndarray:
    if len(S) < 2:
        return np.zeros(len(S))
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(S, axis=0), axis=1))])


def finite_or_nan(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    return np.where(np.isfinite(a), a, np.nan)


# ============================================================================ per-path data
class PathData:
    """What the report shows of one planner's path (full resolution; decimated when drawn)."""

    def __init__(self, setup, result):
        from ..path.polyline import headings_and_pitch

        S = np.asarray(result.samples, dtype=np.float64).reshape(-1, 3)
        self.samples = S
        self.s = arc_length(S)
        if result.headings_rad is not None and len(result.headings_rad) == len(S):
            psi, theta = np.asarray(result.headings_rad), np.asarray(result.pitch_rad)
        else:
            psi, theta = headings_and_pitch(S)
        self.heading_deg = np.degrees(np.unwrap(psi)) if len(psi) else psi
        self.heading_wrapped_deg = np.degrees(np.mod(psi, 2 * np.pi))
        self.pitch_deg = np.degrees(theta)
        self.clearance = finite_or_nan(setup.world.clearance(S)) if len(S) else np.zeros(0)
        self.keep = decimate(len(S), MAX_PATH_POINTS, corner_samples(S))



def paths_of(setup, runs: dict) -> dict:
    """The :class:`PathData` of every run that found a path of at least two samples."""
    return {name: PathData(setup, result) for name, (result, _) in runs.items()
            if result.found and len(result.samples) > 1}


def flown_series(runs: dict, flown: dict | None) -> Iterator[tuple[str, str, np.ndarray, np.ndarray, Any]]:
    """Each flown trajectory with what every plot of it needs.

    Yields ``(name, colour, positions (N, 3) m, decimation index, track)``; tracks without
    samples are skipped; the colour matches the planner's planned path.
    """
    for i, (name, tr) in enumerate((flown or {}).items()):
        if tr is None or len(getattr(tr, "t", [])) == 0:
            continue
        colour = colour_of(name, list(runs).index(name) if name in runs else i)
        P = np.asarray(tr.eta)[:, :3]
        yield name, colour, P, decimate(len(P), MAX_PATH_POINTS), tr
