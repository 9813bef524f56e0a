"""Exact distance from points to a union of equal voxel cubes: a bounding-box tree over Morton order, compiled.

The cubes (voxels of one grid) are sorted along the Morton (Z-order) curve of
their indices and cut into leaves of :data:`LEAF` consecutive cubes; an implicit
complete binary tree over the leaves keeps the tight bounding box of each
node's cubes.  A query descends nearer child first and skips a node whose box
is already no nearer than the best cube found -- a cube inside a box is never
nearer than the box -- so the answer is the exact minimum over all cubes.
Consecutive points usually share their nearest leaf (a block of the safety
field is 16^3 neighbouring voxel centres), so each query starts from the
previous point's best leaf.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: Cubes per leaf of the tree.
LEAF = 8


class BoxSet(NamedTuple):
    """Cubes of half-extent ``half`` (metres) at ``centres`` in Morton order, with their box tree (numba-passable).

    Node ``n`` of the implicit tree (root 1, children ``2n`` and ``2n + 1``; the leaves
    are nodes ``n_leaves .. 2 n_leaves - 1``, ``n_leaves`` a power of two) has the box
    ``lo[n] .. hi[n]`` (metres; empty nodes have ``lo = +inf``).  Leaf ``l`` holds cubes
    ``l * LEAF .. min((l + 1) * LEAF, K) - 1``.
    """

    centres: np.ndarray
    half: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n_leaves: int


def _spread(v: np.ndarray) -> np.ndarray:
    """The bits of 21-bit integers spread to every third bit (for a 63-bit Morton key)."""
    x = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def _morton_order(v: np.ndarray) -> np.ndarray:
    """The permutation that sorts voxel rows (int (K, 3)) along the Morton curve (stable)."""
    u = v - v.min(axis=0)  # the neighbours of a set may have index -1
    key = (_spread(u[:, 0]) << np.uint64(2)) | (_spread(u[:, 1]) << np.uint64(1)) | _spread(u[:, 2])
    return np.argsort(key, kind="stable")


def _tree(centres: np.ndarray, half: np.ndarray) -> BoxSet:
    """The :class:`BoxSet` of boxes ``centres +- half`` already in Morton order."""
    K = len(centres)
    if K == 0:
        return BoxSet(np.zeros((0, 3)), half, np.full((2, 3), np.inf), np.full((2, 3), -np.inf), 1)
    centres = np.ascontiguousarray(centres, dtype=np.float64)
    n_leaves = 1
    while n_leaves * LEAF < K:
        n_leaves *= 2
    lo = np.full((2 * n_leaves, 3), np.inf)
    hi = np.full((2 * n_leaves, 3), -np.inf)
    first = np.arange(0, K, LEAF)
    lo[n_leaves:n_leaves + len(first)] = np.minimum.reduceat(centres - half, first, axis=0)
    hi[n_leaves:n_leaves + len(first)] = np.maximum.reduceat(centres + half, first, axis=0)
    n = n_leaves // 2
    while n >= 1:  # parents from children, one level at a time
        lo[n:2 * n] = np.minimum(lo[2 * n:4 * n:2], lo[2 * n + 1:4 * n:2])
        hi[n:2 * n] = np.maximum(hi[2 * n:4 * n:2], hi[2 * n + 1:4 * n:2])
        n //= 2
    return BoxSet(centres, half, lo, hi, n_leaves)


def box_set(origin, resolution, voxels: np.ndarray) -> BoxSet:
    """The :class:`BoxSet` of voxel cubes (int (K, 3) indices of a grid with this origin and resolution, metres)."""
    origin = np.asarray(origin, dtype=np.float64)
    res = np.asarray(resolution, dtype=np.float64)
    v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
    if len(v) == 0:
        return _tree(np.zeros((0, 3)), 0.5 * res)
    v = v[_morton_order(v)]
    return _tree(origin + (v + 0.5) * res, 0.5 * res)


def point_set(points_m, voxels: np.ndarray) -> BoxSet:
    """The :class:`BoxSet` of points (metres, (K, 3); boxes of zero size), ordered by their voxels (int (K, 3)).

    ``box_distances`` over it is the exact distance to the nearest point.
    """
    P = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
    if len(P) != len(v):
        raise ValueError("point_set: one voxel row per point")
    if len(P) == 0:
        return _tree(P, np.zeros(3))
    return _tree(P[_morton_order(v)], np.zeros(3))


@njit(cache=True, inline="always")
def _axis_gap(p, lo, hi):
    """Distance from coordinate p to the interval lo .. hi (0 inside; inf for an empty interval)."""
    if p < lo:
        return lo - p
    if p > hi:
        return p - hi
    return 0.0


@njit(cache=True, inline="always")
def _gap2(p0, p1, p2, lo, hi, n):
    """Squared distance from a point to the box of node ``n``."""
    g0 = _axis_gap(p0, lo[n, 0], hi[n, 0])
    g1 = _axis_gap(p1, lo[n, 1], hi[n, 1])
    g2 = _axis_gap(p2, lo[n, 2], hi[n, 2])
    return g0 * g0 + g1 * g1 + g2 * g2


@njit(cache=True, inline="always")
def _scan_leaf(bs, p0, p1, p2, leaf, best):
    """Least squared cube distance of a leaf's cubes and ``best``."""
    K = bs.centres.shape[0]
    for i in range(leaf * LEAF, min((leaf + 1) * LEAF, K)):
        g0 = max(abs(p0 - bs.centres[i, 0]) - bs.half[0], 0.0)
        g1 = max(abs(p1 - bs.centres[i, 1]) - bs.half[1], 0.0)
        g2 = max(abs(p2 - bs.centres[i, 2]) - bs.half[2], 0.0)
        d = g0 * g0 + g1 * g1 + g2 * g2
        if d < best:
            best = d
    return best


@njit(cache=True)
def _distances(bs, P, out):
    nl = bs.n_leaves
    stack = np.empty(128, dtype=np.int64)
    last = 0  # the previous point's best leaf
    for n in range(P.shape[0]):
        p0, p1, p2 = P[n, 0], P[n, 1], P[n, 2]
        best = _scan_leaf(bs, p0, p1, p2, last, np.inf)
        best_leaf = last
        top = 0
        stack[0] = 1
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if _gap2(p0, p1, p2, bs.lo, bs.hi, node) >= best:
                continue
            if node >= nl:
                leaf = node - nl
                if leaf != last:
                    b = _scan_leaf(bs, p0, p1, p2, leaf, best)
                    if b < best:
                        best = b
                        best_leaf = leaf
                continue
            a = 2 * node
            ga = _gap2(p0, p1, p2, bs.lo, bs.hi, a)
            gb = _gap2(p0, p1, p2, bs.lo, bs.hi, a + 1)
            # push the farther child first so the nearer one is searched first
            if ga <= gb:
                if gb < best:
                    stack[top] = a + 1
                    top += 1
                if ga < best:
                    stack[top] = a
                    top += 1
            else:
                if ga < best:
                    stack[top] = a
                    top += 1
                if gb < best:
                    stack[top] = a + 1
                    top += 1
        last = best_leaf
        out[n] = np.sqrt(best)


def box_distances(bs: BoxSet, points_m) -> np.ndarray:
    """Exact distance (metres) from each point (rows, metres) to the union of the cubes; ``inf`` if there are none.

    Parameters
    ----------
    bs : BoxSet
    points_m : array_like, (N, 3)

    Returns
    -------
    ndarray, float64, (N,)
    """
    P = np.ascontiguousarray(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
    if len(bs.centres) == 0:
        return np.full(len(P), np.inf)
    out = np.empty(len(P))
    _distances(bs, P, out)
    return out
