"""Numerical checks of sampled 3D paths: Menger curvature, horizontal curvature and pitch."""

from __future__ import annotations

import numpy as np

# --------------------------------------------------------------------------
# numerical checks


def menger_curvature(P: np.ndarray) -> np.ndarray:
    """Curvature of the circle through each three consecutive points, 1/m."""
    a = P[1:-1] - P[:-2]
    b = P[2:] - P[1:-1]
    c = P[2:] - P[:-2]
    if P.shape[1] == 2:
        cross = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    else:
        cross = np.linalg.norm(np.cross(a, b), axis=1)
    den = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    tiny = den <= 1e-300
    return np.where(tiny, 0.0, 2.0 * cross / np.where(tiny, 1.0, den))


def max_curvature_and_pitch(samples) -> tuple[float, float]:
    """Maximum horizontal curvature and pitch, measured from sampled positions.

    Parameters
    ----------
    samples : array_like, shape (N, >=3)
        Positions ``x_m, y_m, z_m`` in the first three columns (extra columns
        are ignored), e.g. :meth:`Dubins3DPath.sample` output.

    Returns
    -------
    (kappa_h_max, pitch_max) : tuple of float
        Largest curvature (1/m) of the horizontal projection, from the circle
        through each three consecutive projected points (exact on circles),
        and the largest ``|atan2(dz, dxy)|`` (radians) over consecutive
        chords.  The chord pitch overestimates on horizontal arcs by a
        relative ``~(step * kappa)**2 / 24``; sample densely when comparing
        against a limit.
    """
    P = np.asarray(samples, dtype=np.float64)[:, :3]
    if len(P) < 2:
        return 0.0, 0.0
    d = np.diff(P, axis=0)
    pitch = np.arctan2(np.abs(d[:, 2]), np.hypot(d[:, 0], d[:, 1]))
    moving = np.linalg.norm(d, axis=1) > 0.0
    pmax = float(pitch[moving].max()) if moving.any() else 0.0
    xy = P[:, :2][np.r_[True, np.hypot(d[:, 0], d[:, 1]) > 0.0]]
    kmax = float(menger_curvature(xy).max()) if len(xy) >= 3 else 0.0
    return kmax, pmax


def max_curvature_3d(samples) -> float:
    """Maximum 3D curvature (1/m) from consecutive sampled positions (see :func:`max_curvature_and_pitch`)."""
    P = np.asarray(samples, dtype=np.float64)[:, :3]
    if len(P) < 3:
        return 0.0
    keep = np.r_[True, np.linalg.norm(np.diff(P, axis=0), axis=1) > 0.0]
    P = P[keep]
    return float(menger_curvature(P).max()) if len(P) >= 3 else 0.0
