"""Heading joins: a planned transit made tangent to the pose it leaves from (and arrives in) with Dubins pieces.

A planner that ignores start and goal headings (the grid planners' smoothing, in
this version) returns a path whose first segment may point anywhere.  The mission
replaces the path's head -- from the start to the first sample ``k`` (at least
``2 rho`` along it) for which it works -- by the planar Dubins path from the start
pose to sample ``k``'s pose (position and the path's own tangent there), with the
height changing linearly; likewise its tail when an arrival heading is asked for.
A join is accepted only when it is collision-free (exact traversal on the
inflated map) and no steeper than the climb limit, so the result is tangent-continuous
at the joins, has curvature at most ``1/rho`` on them, and stays as safe as the map
check; where no join works the planner's path is kept and the heading jump reported.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..path.polyline import headings_and_pitch
from .survey import turn_samples

__all__ = ["heading_join"]

STEP_M = 0.5


def _arc(S: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(S, axis=0), axis=1))])


def _piece_ok(world: Any, P: np.ndarray, max_pitch_rad: float) -> bool:
    if len(P) < 2:
        return False
    d = np.diff(P, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    if np.any(np.abs(d[:, 2]) > np.tan(max_pitch_rad) * np.maximum(h, 1e-9) + 1e-9):
        return False
    return bool(world.polyline_free(P))


def heading_join(world: Any, S: np.ndarray, H: np.ndarray | None, start_heading: float | None,
                 goal_heading: float | None, radius_m: float, max_pitch_rad: float) -> tuple[np.ndarray, dict]:
    """``S`` with its head (and tail) replaced by Dubins joins to the given headings where possible.

    Parameters
    ----------
    world : World
        For the collision check.
    S : (N, 3) array
        The planned samples, metres.
    H : (N,) array or None
        The planner's tangent headings at the samples (radians from +x ccw); None: from chords.
    start_heading, goal_heading : float or None
        Headings to leave and arrive with (None: keep the path's).
    radius_m, max_pitch_rad : float
        The turning radius of the joins and the climb limit they must respect.

    Returns
    -------
    samples : (M, 3) array
    info : dict
        ``start_joined_m`` / ``end_joined_m``: the arc length of the path each join replaced
        (absent where no join was needed or none worked).
    """
    S = np.asarray(S, np.float64)
    info: dict = {}
    if len(S) < 3:
        return S, info
    if H is None or len(H) != len(S):
        H = headings_and_pitch(S)[0]
    s = _arc(S)
    step = max(radius_m, 1.0)
    if start_heading is not None and abs(math.remainder(float(H[0]) - start_heading, 2 * math.pi)) > math.radians(0.5):
        for target in np.arange(2 * radius_m, s[-1] + 1e-9, step / 2):
            k = int(np.searchsorted(s, target))
            if k >= len(S) - 1:
                break
            J = turn_samples(S[0], start_heading, S[k], float(H[k]), radius_m, STEP_M)
            if _piece_ok(world, J, max_pitch_rad):
                S, H = np.vstack([J, S[k + 1:]]), np.concatenate([np.full(len(J), np.nan), H[k + 1:]])
                info["start_joined_m"] = float(s[k])
                break
        s = _arc(S)
    if goal_heading is not None:
        Hn = np.where(np.isnan(H), headings_and_pitch(S)[0], H)
        if abs(math.remainder(float(Hn[-1]) - goal_heading, 2 * math.pi)) > math.radians(0.5):
            for target in np.arange(2 * radius_m, s[-1] + 1e-9, step / 2):
                k = int(np.searchsorted(s, s[-1] - target))
                if k <= 0:
                    break
                J = turn_samples(S[k], float(Hn[k]), S[-1], goal_heading, radius_m, STEP_M)
                if _piece_ok(world, J, max_pitch_rad):
                    S = np.vstack([S[:k], J])
                    info["end_joined_m"] = float(s[-1] - s[k])
                    break
    return S, info
