"""Douglas-Peucker simplification of exported tracks (``--export-tolerance``; docs/exports.md)."""

from __future__ import annotations

import itertools

import numpy as np


def simplify_indices(points_m, tolerance_m: float, keep=None) -> np.ndarray:
    """Indices of the samples a 3-D Douglas-Peucker simplification keeps.

    Every dropped sample lies within ``tolerance_m`` (metres, Euclidean, to the segment) of the
    kept polyline's segment that spans it; the first and last samples and those flagged in
    ``keep`` (bool, same length) are always kept, and the simplification never crosses them.
    Distances are :func:`ftastar.vehicle.simulate.polyline_distance`'s (exact for one segment).

    Parameters
    ----------
    points_m : array_like (N, 3)
    tolerance_m : float
        > 0.
    keep : array_like of bool (N,), optional

    Returns
    -------
    ndarray of int64
        Increasing indices into ``points_m``.
    """
    from ..vehicle.simulate import polyline_distance

    P = np.ascontiguousarray(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
    n = len(P)
    if n <= 2:
        return np.arange(n, dtype=np.int64)
    kept = np.zeros(n, dtype=bool) if keep is None else np.asarray(keep, dtype=bool).reshape(n).copy()
    kept[0] = kept[-1] = True
    stack = [(a, b) for a, b in itertools.pairwise(np.flatnonzero(kept).tolist()) if b - a > 1]
    while stack:
        a, b = stack.pop()
        d = polyline_distance(P[a + 1:b], P[[a, b]])
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            m = a + 1 + k
            kept[m] = True
            if m - a > 1:
                stack.append((a, m))
            if b - m > 1:
                stack.append((m, b))
    return np.flatnonzero(kept).astype(np.int64)
