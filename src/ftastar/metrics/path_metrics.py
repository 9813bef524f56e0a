"""Metrics of a planned path: length, nodes, clearance, turning, curvature, pitch, risk."""

from __future__ import annotations

import math

import numpy as np

from ..path.polyline import curvature, polyline_length, turning_angles, turning_point_count


def _f(x):
    """JSON-friendly float: None for nan/inf."""
    x = float(x)
    return x if math.isfinite(x) else None


def sample_field(field_padded: np.ndarray, grid, points_m) -> np.ndarray:
    """Nearest-voxel lookup of a padded per-voxel field at points (outside -> 0)."""
    ijk = grid.world_to_voxel(points_m)
    ok = grid.index_in_bounds(ijk)
    out = np.zeros(len(ijk), dtype=np.float64)
    if ok.any():
        idx = grid.padded_flat_index(ijk[ok])
        out[ok] = field_padded.reshape(-1)[idx]
    return out


def risk_integral(field_padded, grid, samples_m) -> float:
    """Integral of the safety field E along the path, ``sum E(mid) * ds`` (metre-weighted)."""
    P = np.asarray(samples_m, dtype=np.float64)
    if len(P) < 2:
        return 0.0
    mid = 0.5 * (P[1:] + P[:-1])
    ds = np.linalg.norm(np.diff(P, axis=0), axis=1)
    return float((sample_field(field_padded, grid, mid) * ds).sum())


def risk_integral_exact(safety_fn, samples_m) -> float:
    """``sum E(mid) * ds`` with E evaluated exactly at segment midpoints by ``safety_fn(points)``."""
    P = np.asarray(samples_m, dtype=np.float64)
    if len(P) < 2:
        return 0.0
    mid = 0.5 * (P[1:] + P[:-1])
    ds = np.linalg.norm(np.diff(P, axis=0), axis=1)
    return float((safety_fn(mid) * ds).sum())


def path_metrics(world, result, field_padded: np.ndarray | None = None, safety_fn=None) -> dict:
    """Metrics of a :class:`~ftastar.planners.base.PlanResult` in ``world``.

    Returns a dict (JSON-serialisable; unbounded values are None):
    ``length_m``, ``n_waypoints``, ``turning_points``, ``max_turn_angle_deg``,
    ``min_clearance_m`` and ``mean_clearance_m`` (distance of the path samples
    to the un-inflated obstacle surfaces), ``max_curvature`` (1/m; None for a
    polyline with corners, whose curvature is unbounded), ``max_pitch_deg``,
    ``risk_integral`` (when a safety field or an exact ``safety_fn(points)`` is given; the
    latter is preferred: no grid-sized field is needed).
    """
    if not result.found:
        return {"length_m": None, "n_waypoints": 0, "turning_points": 0, "min_clearance_m": None,
                "mean_clearance_m": None, "max_turn_angle_deg": None, "max_curvature": None,
                "max_pitch_deg": None, "risk_integral": None}
    S = result.samples
    clear = world.clearance(S)
    ang = turning_angles(result.waypoints)
    if result.stats.get("smoothed"):
        k = curvature(S)
        kmax = float(k.max()) if len(k) else 0.0
    else:
        kmax = math.inf if np.any(ang > 1e-6) else 0.0
    pitch = np.abs(result.pitch_rad) if result.pitch_rad is not None else np.zeros(1)
    out = {
        "length_m": _f(polyline_length(S)),
        "n_waypoints": int(len(result.waypoints)),
        "turning_points": turning_point_count(result.waypoints),
        "max_turn_angle_deg": _f(np.degrees(ang.max())) if len(ang) else 0.0,
        "min_clearance_m": _f(clear.min()),
        "mean_clearance_m": _f(clear[np.isfinite(clear)].mean()) if np.isfinite(clear).any() else None,
        "max_curvature": _f(kmax),
        "max_pitch_deg": _f(np.degrees(pitch.max())) if len(pitch) else 0.0,
    }
    if safety_fn is not None:
        out["risk_integral"] = _f(risk_integral_exact(safety_fn, S))
    elif field_padded is not None:
        out["risk_integral"] = _f(risk_integral(field_padded, world.grid, S))
    else:
        out["risk_integral"] = None
    return out
