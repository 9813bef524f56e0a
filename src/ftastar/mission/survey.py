"""The survey lawnmower in local metres: line direction, lines over a polygon, line order, turns.

Pure geometry (shapely for the polygon, the planar Dubins path of
:mod:`ftastar.path.dubins` for turns); the map checks and detours are in
:mod:`ftastar.mission.plan`.  Angles here are mathematical (radians from +x,
counter-clockwise); compass bearings are ``90 deg - angle``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..path.dubins import dubins_shortest

__all__ = [
    "SurveyLine",
    "angle_of_bearing_rad",
    "bearing_of_angle_deg",
    "coverage_fraction",
    "lawnmower_lines",
    "line_order",
    "min_width_direction",
    "turn_samples",
]


def bearing_of_angle_deg(angle_rad: float) -> float:
    """Compass bearing (degrees clockwise from grid north, [0, 360)) of a mathematical angle."""
    return float(np.mod(90.0 - math.degrees(angle_rad), 360.0))


def angle_of_bearing_rad(bearing_deg: float) -> float:
    """Mathematical angle (radians from +x, counter-clockwise) of a compass bearing (grid north)."""
    return math.radians(90.0 - float(bearing_deg))


def min_width_direction(polygon: Any) -> tuple[float, float]:
    """The line direction that needs the fewest lawnmower lines, and the polygon's width across it.

    The width of a polygon across lines of direction ``theta`` is the extent of its
    convex hull along the normal; it is smallest along an edge of the hull (rotating
    calipers), so every hull edge is tried.

    Parameters
    ----------
    polygon : shapely Polygon or MultiPolygon, local metres

    Returns
    -------
    theta_rad : float
        Line direction, radians from +x counter-clockwise, in [0, pi).
    width_m : float
        The polygon's extent across the lines, metres.
    """
    hull = np.asarray(polygon.convex_hull.exterior.coords)[:-1]
    best = (0.0, math.inf)
    for i in range(len(hull)):
        e = hull[(i + 1) % len(hull)] - hull[i]
        if not np.any(e):
            continue
        theta = math.atan2(e[1], e[0]) % math.pi
        n = np.array([-math.sin(theta), math.cos(theta)])
        w = float(np.ptp(hull @ n))
        if w < best[1] - 1e-9:
            best = (theta, w)
    return best


@dataclass
class SurveyLine:
    """One lawnmower line: its pieces inside the polygon (each (2, 2): start, end), in travel order."""

    index: int
    offset_m: float
    pieces: list[np.ndarray]

    @property
    def start(self) -> np.ndarray:
        return self.pieces[0][0]

    @property
    def end(self) -> np.ndarray:
        return self.pieces[-1][1]

    def reversed(self) -> SurveyLine:
        """The same line flown the other way."""
        return SurveyLine(self.index, self.offset_m, [p[::-1].copy() for p in self.pieces[::-1]])

    @property
    def length_m(self) -> float:
        return float(sum(np.linalg.norm(p[1] - p[0]) for p in self.pieces))


def lawnmower_lines(polygon: Any, spacing_m: float, theta_rad: float) -> list[SurveyLine]:
    """Parallel lines ``spacing_m`` apart across ``polygon``, along direction ``theta_rad``.

    The lines are centred across the polygon (``n = ceil(width / spacing)`` lines, the
    outer ones at most half a spacing inside the boundary, so swaths of width
    ``spacing_m`` cover it); each line is clipped to the polygon (a concave polygon may
    cut a line into several pieces) and every line runs along +theta, in offset order.
    """
    import shapely

    c, s = math.cos(theta_rad), math.sin(theta_rad)
    R = np.array([[c, s], [-s, c]])  # world -> line frame (x' along the lines)
    coords = np.asarray(polygon.convex_hull.exterior.coords) @ R.T
    (x0, y0), (x1, y1) = coords.min(axis=0), coords.max(axis=0)
    width = y1 - y0
    n = max(1, math.ceil(width / spacing_m - 1e-9))
    first = y0 + 0.5 * (width - (n - 1) * spacing_m)
    lines = []
    for k in range(n):
        yk = first + k * spacing_m
        a = np.array([x0 - 1.0, yk]) @ R
        b = np.array([x1 + 1.0, yk]) @ R
        cut = shapely.intersection(polygon, shapely.LineString([a, b]))
        segs = [np.asarray(g.coords)[[0, -1]] for g in getattr(cut, "geoms", [cut])
                if g.geom_type == "LineString" and g.length > 1e-6]
        pieces = []
        for seg in segs:
            along = (seg @ R.T)[:, 0]
            pieces.append(seg if along[1] >= along[0] else seg[::-1].copy())
        pieces.sort(key=lambda p: float((p[0] @ R.T)[0]))
        if pieces:
            lines.append(SurveyLine(k, float(yk - first), pieces))
    return lines


def coverage_fraction(polygon: Any, lines: list[SurveyLine], swath_m: float) -> float:
    """Fraction of the polygon's area within ``swath_m / 2`` across a line (flat ends): the survey's coverage."""
    import shapely

    swaths = [shapely.LineString(p).buffer(swath_m / 2.0, cap_style="flat") for ln in lines for p in ln.pieces]
    if not swaths:
        return 0.0
    return float(shapely.intersection(shapely.union_all(swaths), polygon).area / polygon.area)


def line_order(n: int, spacing_m: float, radius_m: float, turn: str) -> list[int]:
    """The order the lines are flown in.

    ``dubins``/``bulb``: line by line (a turn narrower than ``2 radius`` becomes a
    Dubins "bulb").  ``skip``: when ``spacing < 2 radius``, consecutive lines are at
    least ``m = ceil(2 radius / spacing)`` lines apart where possible (the nearest
    unvisited line at that distance; otherwise the farthest unvisited one), so the
    turns are plain U-turns.
    """
    if turn != "skip" or spacing_m >= 2.0 * radius_m or n <= 2:
        return list(range(n))
    m = math.ceil(2.0 * radius_m / spacing_m)
    order, left = [0], set(range(1, n))
    while left:
        i = order[-1]
        far = [j for j in left if abs(j - i) >= m]
        j = min(far, key=lambda j: (abs(j - i), j)) if far else max(left, key=lambda j: (abs(j - i), -j))
        order.append(j)
        left.remove(j)
    return order


def turn_samples(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float, radius_m: float,
                 step_m: float = 0.5) -> np.ndarray:
    """The planar Dubins turn from pose ``(p0, h0)`` to ``(p1, h1)`` at ``radius_m``, sampled (M, 3).

    ``p0``/``p1`` are 3D; the height changes linearly along the turn.
    """
    path = dubins_shortest((float(p0[0]), float(p0[1]), h0), (float(p1[0]), float(p1[1]), h1), radius_m)
    Q = path.sample(step_m)
    f = np.linspace(0.0, 1.0, len(Q))
    z = (1.0 - f) * float(p0[2]) + f * float(p1[2])
    return np.column_stack([Q[:, 0], Q[:, 1], z])
