"""Polyline utilities: length, resampling, headings, turning angles (vectorised)."""

from __future__ import annotations

import numpy as np


def polyline_length(points_m) -> float:
    """Total length of a polyline, metres."""
    P = np.asarray(points_m, dtype=np.float64)
    if len(P) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


def resample_polyline(points_m, max_step_m: float = 0.5) -> np.ndarray:
    """Points along a polyline every <= ``max_step_m``, keeping every vertex.

    Each segment is split into ``ceil(len / max_step)`` equal parts, so the
    resampled polyline has exactly the original length and shape.
    """
    P = np.asarray(points_m, dtype=np.float64)
    if len(P) < 2:
        return P.copy()
    seg = np.diff(P, axis=0)
    L = np.linalg.norm(seg, axis=1)
    n = np.maximum(np.ceil(L / max_step_m).astype(np.int64), 1)
    starts = np.repeat(P[:-1], n, axis=0)
    dirs = np.repeat(seg, n, axis=0)
    # fraction of each sub-step within its segment
    offs = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    frac = offs / np.repeat(n, n)
    out = starts + dirs * frac[:, None]
    return np.vstack([out, P[-1:]])


FILL_RULES = ("previous", "next", "nearest")


def segment_headings(points_m, min_horizontal_m: float = 1e-9, fill: str = "nearest") -> np.ndarray:
    """Heading (rad, from +x counter-clockwise) of each segment of a polyline.

    A segment whose horizontal length is at most ``min_horizontal_m`` (vertical
    or zero-length) has no heading of its own; it takes that of a neighbouring
    segment which has one: ``fill="previous"`` (the last one before it),
    ``"next"`` (the first one after it) or ``"nearest"`` (ties go to the earlier
    one).  Where the rule finds none (leading or trailing vertical segments) the
    other side's nearest is used; if no segment has a heading, all are 0.

    Parameters
    ----------
    points_m : (n, 3) array
        Polyline vertices, metres.
    min_horizontal_m : float
        Horizontal length below which a segment counts as vertical, metres.
    fill : {"previous", "next", "nearest"}

    Returns
    -------
    ndarray, (n - 1,)
    """
    if fill not in FILL_RULES:
        raise ValueError(f"fill must be one of {FILL_RULES}, got {fill!r}")
    P = np.asarray(points_m, dtype=np.float64)
    d = np.diff(P, axis=0)
    psi = np.arctan2(d[:, 1], d[:, 0])
    valid = np.hypot(d[:, 0], d[:, 1]) > min_horizontal_m
    if valid.all() or len(psi) == 0:
        return psi
    if not valid.any():
        return np.zeros(len(psi))
    n = len(psi)
    ar = np.arange(n)
    prev = np.maximum.accumulate(np.where(valid, ar, -1))  # last valid at or before i (-1: none)
    nxt = np.minimum.accumulate(np.where(valid, ar, n)[::-1])[::-1]  # first valid at or after i (n: none)
    if fill == "previous":
        idx = np.where(prev >= 0, prev, nxt)
    elif fill == "next":
        idx = np.where(nxt < n, nxt, prev)
    else:
        use_prev = (prev >= 0) & ((nxt >= n) | (ar - prev <= nxt - ar))
        idx = np.where(use_prev, prev, nxt)
    return psi[idx]


def headings_and_pitch(points_m) -> tuple[np.ndarray, np.ndarray]:
    """Heading (rad, from +x counter-clockwise) and pitch (rad, + climbing) per point.

    Taken from the segment leaving each point (the last point repeats the last
    segment).  Zero-length segments inherit the previous direction; vertical
    segments keep their pitch and inherit the previous heading
    (:func:`segment_headings` with ``fill="previous"``).
    """
    P = np.asarray(points_m, dtype=np.float64)
    if len(P) < 2:
        return np.zeros(len(P)), np.zeros(len(P))
    d = np.diff(P, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    psi = segment_headings(P, 1e-9, fill="previous")
    theta = np.arctan2(d[:, 2], h)
    zero = np.linalg.norm(d, axis=1) < 1e-12
    if zero.any():
        idx = np.where(~zero, np.arange(len(d)), 0)
        np.maximum.accumulate(idx, out=idx)
        theta = theta[idx]
    return np.append(psi, psi[-1]), np.append(theta, theta[-1])


def _turns(points_m, eps: float):
    """Turning angle (rad) at each interior vertex and the lengths of the (non-degenerate) segments."""
    P = np.asarray(points_m, dtype=np.float64)
    if len(P) < 3:
        return np.zeros(0), np.zeros(0)
    d = np.diff(P, axis=0)
    n = np.linalg.norm(d, axis=1)
    keep = n > eps
    d, n = d[keep], n[keep]
    if len(d) < 2:
        return np.zeros(0), n
    u = d / n[:, None]
    return np.arccos(np.clip((u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)), n


def turning_angles(points_m) -> np.ndarray:
    """Angle (rad) between consecutive segment directions at each interior vertex."""
    return _turns(points_m, 1e-12)[0]


def turning_point_count(points_m, tol_rad: float = 1e-6) -> int:
    """Number of vertices where the direction changes by more than ``tol_rad``."""
    return int(np.count_nonzero(turning_angles(points_m) > tol_rad))


def curvature(points_m) -> np.ndarray:
    """Discrete curvature (1/m) at interior samples: turning angle / mean adjacent step."""
    ang, n = _turns(points_m, 1e-9)
    if len(ang) == 0:
        return ang
    return ang / (0.5 * (n[:-1] + n[1:]))
