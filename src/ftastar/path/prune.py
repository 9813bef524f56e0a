"""Redundant-node removal, paper §3.3.1 (eq. 27, Figure 7).

From an anchor waypoint, the farthest later waypoint that can be reached in a
straight line replaces everything in between, if

1. the segment is collision-free in the inflated grid (exact voxel traversal,
   :func:`ftastar.world.validity.segment_free`), and
2. its potential profile ``V`` (eq. 27: the safety potential of the voxels the
   segment passes) does not exceed that of the path it replaces:
   ``max V(shortcut) <= max V(original stretch) + tol``.  Both maxima are taken
   over exactly the voxels the segment traverses -- the same traversal as the
   collision check (:func:`ftastar.world.validity.segment_max`), not over samples.

Eq. 27's decision rule "``V_{i,i-1} = V_{i,i+1}``" compares two sets of potential
values for equality, which real-valued fields never satisfy; we read it as "the
shortcut is no more exposed than the original", with the tolerance ``tol``
(unit-amplitude field units) a documented parameter.  The scan is greedy and
farthest-first, compiled; the result never has more waypoints than the input.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..fields.safety import with_field_blocks
from ..numba_cache import key_cache_on_sources
from ..world.store import blocks_of_dense
from ..world.validity import ZERO_FIELD, dense_field_view, segment_free, segment_max

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("dubins.py", "prune.py", "../world/validity.py"))


@njit(cache=True)
def prune_indices(occ, field, use_field, P, tol):
    """Compiled greedy farthest-first pruning of the polyline P (metres); indices of the kept vertices.

    From each kept vertex the farthest later vertex wins whose segment is free in
    ``occ`` (:class:`~ftastar.world.validity.Occupancy`) and, when ``use_field``,
    whose field maximum over the traversed voxels (:func:`segment_max`) is at most
    the running maximum of the original stretch + ``tol``.  Without the field this
    is plain line-of-sight pruning (ACO uses it as such).
    """
    n = P.shape[0]
    # potential profile of the original path: max over each original segment
    seg_max = np.zeros(max(n - 1, 1))
    if use_field:
        for i in range(n - 1):
            seg_max[i] = max(0.0, segment_max(field, occ, P[i], P[i + 1]))
    keep = np.empty(n, dtype=np.int64)
    m = 0
    a = 0
    keep[m] = 0
    m += 1
    run = np.empty(n)
    while a < n - 1:
        # running max of the original profile from a to every later node
        cur = 0.0
        run[a] = 0.0
        for j in range(a + 1, n):
            cur = max(cur, seg_max[j - 1])
            run[j] = cur
        nxt = a + 1
        for j in range(n - 1, a + 1, -1):
            if not segment_free(occ, P[a], P[j]):
                continue
            if use_field:
                v = segment_max(field, occ, P[a], P[j])
                if v > run[j] + tol:
                    continue
            nxt = j
            break
        keep[m] = nxt
        m += 1
        a = nxt
    return keep[:m].copy()


def prune_waypoints(world, waypoints_m, field=None, tol: float = 0.02) -> np.ndarray:
    """Indices of the waypoints that survive redundant-node removal.

    Parameters
    ----------
    world : World
        Its inflated occupancy (``world.occupancy``) is the collision model.
    waypoints_m : (n, 3) array
    field : SafetyField or ndarray, optional
        Unit-amplitude safety field (a :class:`~ftastar.fields.SafetyField`, filled where
        the shortcuts pass, or a padded float32 array); without it only rule 1 applies.
    tol : float
        Allowed rise of the profile maximum (unit-amplitude field units).

    Returns
    -------
    ndarray of int64
        Increasing indices into ``waypoints_m``, first and last included.
    """
    P = np.ascontiguousarray(waypoints_m, dtype=np.float64)
    if len(P) <= 2:
        return np.arange(len(P))
    if field is None:
        return prune_indices(world.occupancy, ZERO_FIELD, False, P, float(tol))
    if isinstance(field, np.ndarray):
        occ = world.occupancy
        view = dense_field_view(field) if occ.nblocks == (1, 1, 1) else blocks_of_dense(occ, world.grid, field)
        return prune_indices(world.occupancy, view, True, P, float(tol))
    return with_field_blocks(field, lambda view: prune_indices(world.occupancy, view, True, P, float(tol)))
