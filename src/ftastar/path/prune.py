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

With a field the two conditions are checked in one walk that stops at the first
blocked voxel or the first value above the bound
(:func:`ftastar.world.validity.segment_within`): a lazily filled field is filled only
up to where a shortcut is rejected, and a shortcut rejected once is not walked again
after a fill.  The decisions are exactly those of the two full traversals.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..numba_cache import key_cache_on_sources
from ..world.store import blocks_of_dense
from ..world.validity import (
    NOT_WITHIN,
    WITHIN_UNKNOWN,
    ZERO_FIELD,
    dense_field_view,
    needed_blocks,
    segment_free,
    segment_max,
    segment_within,
)

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("dubins.py", "prune.py", "../world/validity.py"))


@njit(cache=True, inline="always")
def _running_max(seg_max, a, run):
    """``run[j]`` = max of the original profile from anchor ``a`` to node ``j`` (``run[a] = 0``)."""
    cur = 0.0
    run[a] = 0.0
    for j in range(a + 1, run.shape[0]):
        cur = max(cur, seg_max[j - 1])
        run[j] = cur


@njit(cache=True)
def _profile(field, occ, P):
    """The original path's potential profile: ``max(0, segment_max)`` over each of its segments."""
    n = P.shape[0]
    seg_max = np.zeros(max(n - 1, 1))
    for i in range(n - 1):
        seg_max[i] = max(0.0, segment_max(field, occ, P[i], P[i + 1]))
    return seg_max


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
    seg_max = _profile(field, occ, P) if use_field else np.zeros(max(n - 1, 1))
    keep = np.empty(n, dtype=np.int64)
    m = 0
    a = 0
    keep[m] = 0
    m += 1
    run = np.empty(n)
    while a < n - 1:
        _running_max(seg_max, a, run)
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


@njit(cache=True)
def _prune_bounded(occ, field, P, tol, seg_max, keep, state, rejected):
    """:func:`prune_indices` with the field, resumable: True when done, False when a pass needs blocks.

    ``state = [kept so far, anchor]`` and ``keep`` carry the decisions taken (each final:
    made on filled blocks only) across passes; ``rejected[j]`` marks the anchor's shortcuts
    already refused.  At an anchor whose answer depends on an unfilled block, the scan
    goes on to the first sure shortcut (recording the blocks the others need) and returns.
    """
    n = P.shape[0]
    m = state[0]
    a = state[1]
    run = np.empty(n)
    while a < n - 1:
        _running_max(seg_max, a, run)
        nxt = a + 1
        unknown = False
        for j in range(n - 1, a + 1, -1):
            if rejected[j]:
                continue
            r = segment_within(field, occ, P[a], P[j], run[j] + tol)
            if r == NOT_WITHIN:
                rejected[j] = True
                continue
            if r == WITHIN_UNKNOWN:
                unknown = True
                continue
            nxt = j
            break
        if unknown:
            break
        keep[m] = nxt
        m += 1
        a = nxt
        rejected[:] = False
    state[0] = m
    state[1] = a
    return a >= n - 1


def _prune_field(occ, P: np.ndarray, tol: float, view_of, fill) -> np.ndarray:
    """Drive :func:`_prune_bounded` until no block is missing (``view_of()`` a FieldView, ``fill(ids)``)."""
    n = len(P)
    while True:
        view = view_of()
        view.need[0] = 0
        seg_max = _profile(view, occ, P)
        if view.need[0] == 0:
            break
        fill(needed_blocks(view))
    keep = np.zeros(n, dtype=np.int64)
    state = np.array([1, 0], dtype=np.int64)
    rejected = np.zeros(n, dtype=np.bool_)
    while True:
        view = view_of()
        view.need[0] = 0
        if _prune_bounded(occ, view, P, tol, seg_max, keep, state, rejected):
            return keep[:state[0]].copy()
        fill(needed_blocks(view))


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
    occ = world.occupancy
    if isinstance(field, np.ndarray):
        view = dense_field_view(field) if occ.nblocks == (1, 1, 1) else blocks_of_dense(occ, world.grid, field)
        return _prune_field(occ, P, float(tol), lambda: view, _no_fill)
    return _prune_field(occ, P, float(tol), field.view, field.fill_blocks)


def _no_fill(ids: np.ndarray) -> None:
    raise AssertionError("a complete field has no unfilled block")
