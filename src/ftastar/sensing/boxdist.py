"""Exact distance from points to a union of equal voxel cubes: a two-level box hierarchy, compiled.

The cubes (voxels of one grid) are grouped into cells of :data:`CELL_EDGE`^3 voxels
and the cells into groups of :data:`GROUP_EDGE`^3 voxels; each cell and group
keeps the tight bounding box of its cubes.  A query visits the groups, the cells
of a group and the cubes of a cell only while their box is nearer than the best
cube found so far -- a cube inside a box is never nearer than the box -- so the
answer is the exact minimum over all cubes, and a point far from everything
costs one box test per group.  Consecutive points usually share their nearest
cell (a block of the safety field is 16^3 neighbouring voxel centres), so each
query starts from the previous point's best cell.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: Voxels per edge of the first grouping level (cells).
CELL_EDGE = 8
#: Voxels per edge of the second grouping level (groups); a multiple of CELL_EDGE.
GROUP_EDGE = 64


class BoxSet(NamedTuple):
    """Cubes of half-extent ``half`` (metres) at ``centres``, sorted by group and cell (numba-passable).

    ``cell_lo/hi`` and ``group_lo/hi`` are the tight metre boxes of the cubes of each cell
    and group; cell ``c`` holds cubes ``cell_start[c] .. cell_start[c + 1] - 1``, group
    ``g`` holds cells ``group_start[g] .. group_start[g + 1] - 1``.
    """

    centres: np.ndarray
    half: np.ndarray
    cell_lo: np.ndarray
    cell_hi: np.ndarray
    cell_start: np.ndarray
    group_lo: np.ndarray
    group_hi: np.ndarray
    group_start: np.ndarray


def _key(v: np.ndarray, edge: int) -> np.ndarray:
    c = v // edge
    c = c - c.min(axis=0)
    span = c.max(axis=0) + 1
    return (c[:, 0] * span[1] + c[:, 1]) * span[2] + c[:, 2]


def box_set(origin, resolution, voxels: np.ndarray) -> BoxSet:
    """The :class:`BoxSet` of voxel cubes (int (K, 3) indices of a grid with this origin and resolution, metres)."""
    origin = np.asarray(origin, dtype=np.float64)
    res = np.asarray(resolution, dtype=np.float64)
    v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
    half = 0.5 * res
    if len(v) == 0:
        z3 = np.zeros((0, 3))
        return BoxSet(z3, half, z3, z3, np.zeros(1, np.int64), z3, z3, np.zeros(1, np.int64))
    gk = _key(v, GROUP_EDGE)
    ck = _key(v, CELL_EDGE)
    order = np.lexsort((ck, gk))
    v, gk, ck = v[order], gk[order], ck[order]
    centres = origin + (v + 0.5) * res
    cell_first = np.nonzero(np.r_[True, (ck[1:] != ck[:-1]) | (gk[1:] != gk[:-1])])[0]
    cell_start = np.r_[cell_first, len(v)].astype(np.int64)
    lo = centres - half
    hi = centres + half
    cell_lo = np.minimum.reduceat(lo, cell_first, axis=0)
    cell_hi = np.maximum.reduceat(hi, cell_first, axis=0)
    gk_cell = gk[cell_first]
    group_first = np.nonzero(np.r_[True, gk_cell[1:] != gk_cell[:-1]])[0]
    group_start = np.r_[group_first, len(cell_first)].astype(np.int64)
    group_lo = np.minimum.reduceat(cell_lo, group_first, axis=0)
    group_hi = np.maximum.reduceat(cell_hi, group_first, axis=0)
    return BoxSet(np.ascontiguousarray(centres), half, np.ascontiguousarray(cell_lo), np.ascontiguousarray(cell_hi),
                  cell_start, np.ascontiguousarray(group_lo), np.ascontiguousarray(group_hi), group_start)


@njit(cache=True, inline="always")
def _axis_gap(p, lo, hi):
    """Distance from coordinate p to the interval lo .. hi (0 inside)."""
    if p < lo:
        return lo - p
    if p > hi:
        return p - hi
    return 0.0


@njit(cache=True, inline="always")
def _gap2(p0, p1, p2, lo, hi, i):
    """Squared distance from a point to the box ``lo[i] .. hi[i]``."""
    g0 = _axis_gap(p0, lo[i, 0], hi[i, 0])
    g1 = _axis_gap(p1, lo[i, 1], hi[i, 1])
    g2 = _axis_gap(p2, lo[i, 2], hi[i, 2])
    return g0 * g0 + g1 * g1 + g2 * g2


@njit(cache=True, inline="always")
def _cube2(p0, p1, p2, centres, half, i):
    """Squared distance from a point to cube ``i``."""
    g0 = max(abs(p0 - centres[i, 0]) - half[0], 0.0)
    g1 = max(abs(p1 - centres[i, 1]) - half[1], 0.0)
    g2 = max(abs(p2 - centres[i, 2]) - half[2], 0.0)
    return g0 * g0 + g1 * g1 + g2 * g2


@njit(cache=True, inline="always")
def _scan_cell(bs, p0, p1, p2, c, best):
    for i in range(bs.cell_start[c], bs.cell_start[c + 1]):
        d = _cube2(p0, p1, p2, bs.centres, bs.half, i)
        if d < best:
            best = d
    return best


@njit(cache=True)
def _distances(bs, P, out):
    n_groups = bs.group_lo.shape[0]
    last = 0  # the previous point's best cell
    for n in range(P.shape[0]):
        p0, p1, p2 = P[n, 0], P[n, 1], P[n, 2]
        best = _scan_cell(bs, p0, p1, p2, last, np.inf)
        best_cell = last
        for g in range(n_groups):
            if _gap2(p0, p1, p2, bs.group_lo, bs.group_hi, g) >= best:
                continue
            for c in range(bs.group_start[g], bs.group_start[g + 1]):
                if c == last or _gap2(p0, p1, p2, bs.cell_lo, bs.cell_hi, c) >= best:
                    continue
                b = _scan_cell(bs, p0, p1, p2, c, best)
                if b < best:
                    best = b
                    best_cell = c
        last = best_cell
        out[n] = np.sqrt(best)


def box_distances(bs: BoxSet, points_m) -> np.ndarray:
    """Exact distance (metres) from each point (rows, metres) to the union of the cubes; ``inf`` if there are none."""
    P = np.ascontiguousarray(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
    if len(bs.centres) == 0:
        return np.full(len(P), np.inf)
    out = np.empty(len(P))
    _distances(bs, P, out)
    return out
