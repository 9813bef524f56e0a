"""Redundant-node removal, paper §3.3.1 (eq. 27, Figure 7).

From an anchor waypoint, the farthest later waypoint that can be reached in a
straight line replaces everything in between, if

1. the segment is collision-free in the inflated grid (exact voxel traversal,
   :func:`ftastar.search.kernel.segment_free`), and
2. its potential profile ``V`` (eq. 27: the safety potential of the voxels the
   segment passes) does not exceed that of the path it replaces:
   ``max V(shortcut) <= max V(original stretch) + tol``.

Eq. 27's decision rule "``V_{i,i-1} = V_{i,i+1}``" compares two sets of potential
values for equality, which real-valued fields never satisfy; we read it as "the
shortcut is no more exposed than the original", with the tolerance ``tol``
(unit-amplitude field units) a documented parameter.  The scan is greedy and
farthest-first, compiled; the result never has more waypoints than the input.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..search.kernel import segment_free


@njit(cache=True)
def _segment_max_field(field, nx, ny, nz, origin, res, p, q, step):
    L = np.sqrt(((q - p) ** 2).sum())
    n = max(1, int(np.ceil(L / step)))
    best = 0.0
    for s in range(n + 1):
        t = s / n
        i = int(np.floor((p[0] + t * (q[0] - p[0]) - origin[0]) / res[0]))
        j = int(np.floor((p[1] + t * (q[1] - p[1]) - origin[1]) / res[1]))
        k = int(np.floor((p[2] + t * (q[2] - p[2]) - origin[2]) / res[2]))
        if 0 <= i < nx and 0 <= j < ny and 0 <= k < nz:
            v = field[((i + 1) * (ny + 2) + (j + 1)) * (nz + 2) + (k + 1)]
            if v > best:
                best = v
    return best


@njit(cache=True)
def _prune(blocked, field, use_field, nx, ny, nz, origin, res, P, tol, step):
    n = P.shape[0]
    # potential profile of the original path: max over each original segment
    seg_max = np.zeros(max(n - 1, 1))
    if use_field:
        for i in range(n - 1):
            seg_max[i] = _segment_max_field(field, nx, ny, nz, origin, res, P[i], P[i + 1], step)
    keep = np.empty(n, dtype=np.int64)
    m = 0
    a = 0
    keep[m] = 0
    m += 1
    while a < n - 1:
        # running max of the original profile from a to every later node
        run = np.empty(n)
        cur = 0.0
        run[a] = 0.0
        for j in range(a + 1, n):
            cur = max(cur, seg_max[j - 1])
            run[j] = cur
        nxt = a + 1
        for j in range(n - 1, a + 1, -1):
            if not segment_free(blocked, nx, ny, nz, origin, res, P[a], P[j]):
                continue
            if use_field:
                v = _segment_max_field(field, nx, ny, nz, origin, res, P[a], P[j], step)
                if v > run[j] + tol:
                    continue
            nxt = j
            break
        keep[m] = nxt
        m += 1
        a = nxt
    return keep[:m]


def prune_waypoints(world, waypoints_m, field_padded: np.ndarray | None = None, tol: float = 0.02) -> np.ndarray:
    """Indices of the waypoints that survive redundant-node removal.

    Parameters
    ----------
    world : World
        Its inflated occupancy is the collision model.
    waypoints_m : (n, 3) array
    field_padded : array, optional
        Unit-amplitude safety field (padded float32); without it only rule 1 applies.
    tol : float
        Allowed rise of the profile maximum (unit-amplitude field units).
    """
    P = np.ascontiguousarray(waypoints_m, dtype=np.float64)
    if len(P) <= 2:
        return np.arange(len(P))
    g = world.grid
    nx, ny, nz = g.shape
    use = field_padded is not None
    f = field_padded.reshape(-1) if use else np.zeros(1, dtype=np.float32)
    step = 0.5 * float(g.resolution.min())
    return _prune(world.blocked.reshape(-1), f, use, nx, ny, nz, g.origin, g.resolution, P, float(tol), step)
