"""Traction (gravitational) potential towards the goal, paper eq. 15-17."""

from __future__ import annotations

import numpy as np


def traction_potential(points_m, start_m, goal_m) -> np.ndarray:
    """Eq. 15: ``E_f(p) = |p - goal| / |start - goal|`` -- 1 at the start, 0 at the goal.

    This is also the paper's omega of eq. 24 (distance to goal over ``D_max``,
    with ``D_max = |start - goal|``), which drives the alpha/beta schedule.
    """
    p = np.atleast_2d(np.asarray(points_m, dtype=np.float64))
    g = np.asarray(goal_m, dtype=np.float64)
    dmax = float(np.linalg.norm(np.asarray(start_m, dtype=np.float64) - g))
    d = np.linalg.norm(p - g, axis=-1)
    return d / dmax if dmax > 0 else np.zeros_like(d)


def traction_difference(p1_m, p2_m, start_m, goal_m) -> np.ndarray:
    """Eq. 16: ``dE_f(p1, p2) = E_f(p1) - E_f(p2)``."""
    return traction_potential(p1_m, start_m, goal_m) - traction_potential(p2_m, start_m, goal_m)


def traction_direction(p1_m, p2_m) -> np.ndarray:
    """Eq. 17: the unit vector from p1 towards p2 (direction of decreasing potential along a step)."""
    d = np.asarray(p2_m, dtype=np.float64) - np.asarray(p1_m, dtype=np.float64)
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    return np.divide(d, n, out=np.zeros_like(d), where=n > 0)
