"""Validity of points and straight segments against a world's occupancy (one compiled traversal).

Every planner, the pruning of eq. 27 and the smoothing check free space here,
over ONE value object, :class:`Occupancy`, built once per world
(``world.occupancy``).  It is a NamedTuple, so numba passes it to compiled code
as a single argument; the functions below are compiled and may be called from
compiled callers (``segment_free(occ, p, q)``) or from Python.

Conventions: voxels are cell-centred boxes ``origin + [i, i+1) * res``; a point
or segment outside the grid is not free.

The occupancy is stored in blocks (:mod:`ftastar.world.store`; the dense grid is
the one-block case); only :func:`tiled_blocked` and :func:`field_at_block` read
the arrays directly.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit

#: Sentinels of :attr:`Occupancy.slot` (a block with no stored voxels).
EMPTY = -1  # every voxel of the block is inside the grid and free
FULL = -2  # every voxel is blocked (or outside the grid)
EMPTY_EDGE = -3  # the block's voxels inside the grid are free; it also holds voxels outside the grid


class Occupancy(NamedTuple):
    """A world's inflated occupancy in blocks, as a numba-passable value.

    The grid is tiled in *tiled coordinates* ``t = voxel index + 1`` (so the padding
    layer of the dense layout is ``t = 0`` and ``t = n + 1``), cut into blocks of
    ``block`` voxels.  A block either stores its voxels (``slot >= 0``: ``data[slot *
    BV : (slot + 1) * BV]``, C order inside the block, 1 = blocked, voxels outside the
    grid stored as blocked) or is uniform (:data:`EMPTY`, :data:`FULL`,
    :data:`EMPTY_EDGE`).  The dense layout is the one-block case: one block of the
    padded grid's shape, ``data`` the padded array itself.

    Attributes
    ----------
    slot : ndarray, int32, 1-D
        Per block (C order over ``nblocks``): its slot in ``data`` or a sentinel.
    data : ndarray, uint8, 1-D
        The stored blocks, ``BV = prod(block)`` voxels each.
    shape : tuple of 3 int
        Interior voxel counts ``(nx, ny, nz)``.
    origin : ndarray, float64, (3,)
        World coordinates of the grid's lower corner, metres.
    resolution : ndarray, float64, (3,)
        Voxel edge lengths, metres.
    block : tuple of 3 int
        Voxels per block along each axis.
    nblocks : tuple of 3 int
        Blocks along each axis (covering tiled coordinates ``0 .. n + 1``).
    """

    slot: np.ndarray
    data: np.ndarray
    shape: tuple[int, int, int]
    origin: np.ndarray
    resolution: np.ndarray
    block: tuple[int, int, int]
    nblocks: tuple[int, int, int]


def make_occupancy(grid, blocked_padded: np.ndarray) -> Occupancy:
    """The dense (one-block) :class:`Occupancy` of a padded uint8 grid (a view: no copy).

    Parameters
    ----------
    grid : VoxelGrid
        Its shape, origin (m) and resolution (m).
    blocked_padded : ndarray, uint8, shape ``grid.padded_shape``
        1 = blocked.
    """
    b = np.asarray(blocked_padded)
    if b.dtype != np.uint8 or b.shape != tuple(grid.padded_shape) or not b.flags.c_contiguous:
        raise ValueError("blocked_padded must be C-contiguous uint8 with the grid's padded shape")
    nx, ny, nz = (int(v) for v in grid.shape)
    return Occupancy(np.zeros(1, dtype=np.int32), b.reshape(-1), (nx, ny, nz),
                     np.ascontiguousarray(grid.origin, dtype=np.float64),
                     np.ascontiguousarray(grid.resolution, dtype=np.float64), (nx + 2, ny + 2, nz + 2), (1, 1, 1))


# ------------------------------------------------------------------ voxel lookup
@njit(cache=True, inline="always")
def block_of(occ, tx, ty, tz):
    """(block id, index inside the block) of tiled coordinates (tx, ty, tz)."""
    bx_, by_, bz_ = occ.block
    _, nby, nbz = occ.nblocks
    bx = tx // bx_
    by = ty // by_
    bz = tz // bz_
    return (bx * nby + by) * nbz + bz, ((tx - bx * bx_) * by_ + (ty - by * by_)) * bz_ + (tz - bz * bz_)


@njit(cache=True, inline="always")
def inside(occ, i, j, k):
    """True if voxel (i, j, k) is inside the grid."""
    nx, ny, nz = occ.shape
    return 0 <= i < nx and 0 <= j < ny and 0 <= k < nz


@njit(cache=True, inline="always")
def tiled_blocked(occ, tx, ty, tz):
    """True if the voxel at tiled coordinates (tx, ty, tz) is blocked or outside the grid."""
    nx, ny, nz = occ.shape
    if not (1 <= tx <= nx and 1 <= ty <= ny and 1 <= tz <= nz):
        return True
    b, loc = block_of(occ, tx, ty, tz)
    s = occ.slot[b]
    if s >= 0:
        bx_, by_, bz_ = occ.block
        return occ.data[np.int64(s) * (bx_ * by_ * bz_) + loc] != 0
    return s == FULL


@njit(cache=True)
def voxel_blocked(occ, i, j, k):
    """True if voxel (i, j, k) is blocked or outside the grid."""
    return tiled_blocked(occ, i + 1, j + 1, k + 1)


@njit(cache=True, inline="always")
def free_mask27(occ, tx, ty, tz):
    """Bit mask of the free voxels of the 27-neighbourhood of tiled (tx, ty, tz).

    Bit ``(di + 1) * 9 + (dj + 1) * 3 + (dk + 1)`` is set when voxel
    ``(tx + di, ty + dj, tz + dk)`` is free.
    """
    free = 0
    for di in range(-1, 2):
        for dj in range(-1, 2):
            for dk in range(-1, 2):
                if not tiled_blocked(occ, tx + di, ty + dj, tz + dk):
                    free |= 1 << ((di + 1) * 9 + (dj + 1) * 3 + (dk + 1))
    return free


class FieldView(NamedTuple):
    """A per-voxel float32 field in the blocks of an :class:`Occupancy`, numba-passable.

    ``slot[b] >= 0``: the block's values are ``data[slot * BV : (slot + 1) * BV]``;
    :data:`FIELD_ZERO`: the block is zero; :data:`FIELD_UNFILLED`: not computed yet
    (a compiled reader reads 0 and records the block in ``need``: ``need[0]`` counts the
    requests, ``need[1:]`` holds the first ones; its Python caller fills them and calls
    again, see :func:`ftastar.fields.safety.with_field_blocks` and :func:`needed_blocks`).
    """

    slot: np.ndarray
    data: np.ndarray
    need: np.ndarray


FIELD_UNFILLED = -1
FIELD_ZERO = -2
FIELD_REQUESTED = -3  # unfilled and already recorded in ``need`` by a compiled reader

#: Unfilled blocks a compiled reader records before its caller fills them.
NEED_CAPACITY = 4096


def need_array() -> np.ndarray:
    """A fresh request array for a :class:`FieldView` (``need[0]`` = 0 requests)."""
    return np.zeros(1 + NEED_CAPACITY, dtype=np.int64)


def needed_blocks(view: Any) -> np.ndarray:
    """The distinct blocks a compiled reader asked for (and clears the requests).

    Requested blocks beyond the capacity are set back to unfilled (the next pass asks again).
    """
    n = min(int(view.need[0]), NEED_CAPACITY)
    out = np.unique(view.need[1:1 + n])
    view.need[0] = 0
    view.slot[view.slot == FIELD_REQUESTED] = FIELD_UNFILLED
    return out


def dense_field_view(field_padded: np.ndarray) -> FieldView:
    """The one-block :class:`FieldView` of a padded float32 array (a view)."""
    f = np.ascontiguousarray(field_padded, dtype=np.float32).reshape(-1)
    return FieldView(np.zeros(1, dtype=np.int32), f, need_array())


@njit(cache=True, inline="always")
def field_at_block(field, bv, b, loc):
    """Value of a :class:`FieldView` at (block b, index loc); records an unfilled block in ``field.need``."""
    s = field.slot[b]
    if s >= 0:
        return field.data[np.int64(s) * bv + loc]
    if s == FIELD_UNFILLED:
        field.slot[b] = FIELD_REQUESTED  # record each block once
        c = field.need[0]
        if c < field.need.shape[0] - 1:
            field.need[1 + c] = b
        field.need[0] = c + 1
    return np.float32(0.0)


@njit(cache=True, inline="always")
def field_at(field, occ, i, j, k):
    """Value of a :class:`FieldView` at voxel (i, j, k) (inside the grid)."""
    b, loc = block_of(occ, i + 1, j + 1, k + 1)
    bx_, by_, bz_ = occ.block
    return field_at_block(field, bx_ * by_ * bz_, b, loc)


@njit(cache=True)
def point_free(occ, x, y, z):
    """True if the voxel containing the point (x, y, z) (metres) is free."""
    i = int(np.floor((x - occ.origin[0]) / occ.resolution[0]))
    j = int(np.floor((y - occ.origin[1]) / occ.resolution[1]))
    k = int(np.floor((z - occ.origin[2]) / occ.resolution[2]))
    return not voxel_blocked(occ, i, j, k)


@njit(cache=True)
def points_free(occ, P):
    """True where the voxel containing each point (rows of P, metres) is free (outside = blocked)."""
    out = np.empty(P.shape[0], dtype=np.bool_)
    for n in range(P.shape[0]):
        out[n] = point_free(occ, P[n, 0], P[n, 1], P[n, 2])
    return out


@njit(cache=True)
def occupancy_box(occ, lo, hi):
    """The occupancy of the voxel box ``lo .. hi - 1`` (int64 (3,)), uint8, 1 = blocked or outside."""
    out = np.empty((hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]), dtype=np.uint8)
    for a in range(out.shape[0]):
        for b in range(out.shape[1]):
            for c in range(out.shape[2]):
                out[a, b, c] = 1 if voxel_blocked(occ, lo[0] + a, lo[1] + b, lo[2] + c) else 0
    return out


# ------------------------------------------------------------------ the traversal
_MODE_FREE = 0  # stop at the first blocked (or outside) voxel
_MODE_MAX = 1  # maximum of a field over the voxels inside the grid
_MODE_LIST = 2  # record every voxel
_MODE_BOUND = 3  # stop at a blocked voxel or a field value above ``thr``; note the first unfilled block


@njit(cache=True, inline="always")
def _visit_bound(occ, field, thr, i, j, k, unknown):
    """One voxel of a bounded walk (:func:`segment_within`); returns (stop, first unfilled block or -1)."""
    if voxel_blocked(occ, i, j, k):
        return True, unknown
    if unknown < 0:  # still reading the field: past an unfilled block only the occupancy is checked
        b, loc = block_of(occ, i + 1, j + 1, k + 1)
        s = field.slot[b]
        if s >= 0:
            bx_, by_, bz_ = occ.block
            if float(field.data[np.int64(s) * (bx_ * by_ * bz_) + loc]) > thr:
                return True, unknown
        elif s == FIELD_ZERO:
            if thr < 0.0:  # a zero block reads 0 (a negative bound refuses it)
                return True, unknown
        else:  # unfilled (or already requested)
            unknown = b
    return False, unknown


@njit(cache=True, inline="always")
def _visit(occ, field, mode, i, j, k, acc, out, n_out, thr):
    """One voxel of the traversal; returns (stop, acc, n_out)."""
    if mode == _MODE_BOUND:
        stop, n_out = _visit_bound(occ, field, thr, i, j, k, n_out)
        return stop, acc, n_out
    if mode == _MODE_FREE:
        return voxel_blocked(occ, i, j, k), acc, n_out
    if mode == _MODE_MAX:
        if inside(occ, i, j, k):
            v = float(field_at(field, occ, i, j, k))
            if v > acc:
                acc = v
        return False, acc, n_out
    if n_out < out.shape[0]:
        out[n_out, 0] = i
        out[n_out, 1] = j
        out[n_out, 2] = k
    return False, acc, n_out + 1


@njit(cache=True, inline="always")
def _traverse(occ, p, q, field, mode, out, thr):
    """Exact supercover voxel traversal (Amanatides & Woo 1987) of the closed segment p -> q (metres).

    Visits the voxel of p, then at each boundary crossing every voxel of the box
    spanned by the current voxel and the next: where the segment passes exactly
    through a voxel edge or corner, all voxels sharing it are visited (the grid
    search's no-corner-cutting rule).  Returns ``(stopped, acc, n_out)``
    (:data:`_MODE_BOUND`: ``n_out`` is the first unfilled block met, -1 if none).
    """
    origin = occ.origin
    res = occ.resolution
    u0 = np.empty(3)
    d = np.empty(3)
    cur = np.empty(3, dtype=np.int64)
    end = np.empty(3, dtype=np.int64)
    step = np.empty(3, dtype=np.int64)
    tmax = np.empty(3)
    tdelta = np.empty(3)
    for a in range(3):
        u0[a] = (p[a] - origin[a]) / res[a]
        u1 = (q[a] - origin[a]) / res[a]
        d[a] = u1 - u0[a]
        cur[a] = int(np.floor(u0[a]))
        end[a] = int(np.floor(u1))
        if d[a] > 0:
            step[a] = 1
            tmax[a] = (cur[a] + 1 - u0[a]) / d[a]
            tdelta[a] = 1.0 / d[a]
        elif d[a] < 0:
            step[a] = -1
            tmax[a] = (u0[a] - cur[a]) / -d[a]
            tdelta[a] = -1.0 / d[a]
        else:
            step[a] = 0
            tmax[a] = np.inf
            tdelta[a] = np.inf
    acc = -np.inf
    n_out = -1 if mode == _MODE_BOUND else 0
    stop, acc, n_out = _visit(occ, field, mode, cur[0], cur[1], cur[2], acc, out, n_out, thr)
    if stop:
        return True, acc, n_out
    n_steps = abs(end[0] - cur[0]) + abs(end[1] - cur[1]) + abs(end[2] - cur[2])
    eps = 1e-9
    it = 0
    while it < n_steps:
        tmin = min(tmax[0], min(tmax[1], tmax[2]))
        if tmin > 1.0 + eps:
            break
        # axes crossing a boundary at (numerically) the same parameter
        ax0 = tmax[0] <= tmin + eps
        ax1 = tmax[1] <= tmin + eps
        ax2 = tmax[2] <= tmin + eps
        s0 = step[0] if ax0 else 0
        s1 = step[1] if ax1 else 0
        s2 = step[2] if ax2 else 0
        # every voxel of the box spanned by cur and cur + s
        for a in range(0, (1 if s0 == 0 else 2)):
            for b in range(0, (1 if s1 == 0 else 2)):
                for c in range(0, (1 if s2 == 0 else 2)):
                    if a == 0 and b == 0 and c == 0:
                        continue
                    stop, acc, n_out = _visit(occ, field, mode, cur[0] + a * s0, cur[1] + b * s1, cur[2] + c * s2,
                                              acc, out, n_out, thr)
                    if stop:
                        return True, acc, n_out
        cur[0] += s0
        cur[1] += s1
        cur[2] += s2
        it += (1 if s0 != 0 else 0) + (1 if s1 != 0 else 0) + (1 if s2 != 0 else 0)
        if ax0:
            tmax[0] += tdelta[0]
        if ax1:
            tmax[1] += tdelta[1]
        if ax2:
            tmax[2] += tdelta[2]
    return False, acc, n_out


# read-only constants frozen into the compiled callers (no allocation per call)
#: A field that is zero everywhere (for traversals and pruning that read no field).
ZERO_FIELD = FieldView(np.full(1, FIELD_ZERO, dtype=np.int32), np.zeros(1, dtype=np.float32),
                       np.zeros(1 + NEED_CAPACITY, dtype=np.int64))
_NO_FIELD = ZERO_FIELD
_NO_OUT = np.zeros((0, 3), dtype=np.int64)


@njit(cache=True)
def segment_free(occ, p, q):
    """True if every voxel the closed segment p -> q (metres) touches is free (outside = blocked)."""
    stopped, _, _ = _traverse(occ, p, q, _NO_FIELD, _MODE_FREE, _NO_OUT, 0.0)
    return not stopped


@njit(cache=True)
def segments_free(occ, P, Q):
    """:func:`segment_free` for each row pair of P and Q (metres)."""
    out = np.empty(P.shape[0], dtype=np.bool_)
    for i in range(P.shape[0]):
        out[i] = segment_free(occ, P[i], Q[i])
    return out


@njit(cache=True)
def segment_max(field, occ, p, q):
    """Maximum of a :class:`FieldView` over the voxels the segment p -> q traverses.

    The voxels are those :func:`segment_free` checks (the same traversal); voxels
    outside the grid are skipped.  ``-inf`` if the segment lies wholly outside.  An
    unfilled block reads 0 and is recorded in ``field.need``.
    """
    _, acc, _ = _traverse(occ, p, q, field, _MODE_MAX, _NO_OUT, 0.0)
    return acc


#: Results of :func:`segment_within`.
WITHIN = 0  # free, and the field is at most the bound on every voxel
NOT_WITHIN = 1  # a voxel is blocked (or outside), or the field exceeds the bound on one
WITHIN_UNKNOWN = 2  # free, and within the bound up to an unfilled block (recorded in ``field.need``)


@njit(cache=True)
def segment_within(field, occ, p, q, thr):
    """Whether the segment p -> q (metres) is free and its field maximum at most ``thr``, in one walk.

    The decision of ``segment_free(occ, p, q) and segment_max(field, occ, p, q) <= thr``
    over the same voxels, but the walk stops at the first blocked voxel or the first
    value above ``thr``.  Past the first unfilled block only the occupancy is checked:
    if the segment is blocked further on the answer is :data:`NOT_WITHIN` (no field block
    needed), otherwise that block is recorded in ``field.need`` and the answer is
    :data:`WITHIN_UNKNOWN` (fill it and ask again).  Returns :data:`WITHIN`,
    :data:`NOT_WITHIN` or :data:`WITHIN_UNKNOWN`.
    """
    stopped, _, b = _traverse(occ, p, q, field, _MODE_BOUND, _NO_OUT, thr)
    if stopped:
        return NOT_WITHIN
    if b < 0:
        return WITHIN
    if field.slot[b] == FIELD_UNFILLED:
        field.slot[b] = FIELD_REQUESTED  # record each block once
        c = field.need[0]
        if c < field.need.shape[0] - 1:
            field.need[1 + c] = b
        field.need[0] = c + 1
    return WITHIN_UNKNOWN


@njit(cache=True)
def _segment_voxels(occ, p, q, out):
    _, _, n = _traverse(occ, p, q, _NO_FIELD, _MODE_LIST, out, 0.0)
    return n


def segment_voxels(occ: Occupancy, p_m, q_m) -> np.ndarray:
    """The voxels (int64 rows i, j, k, in traversal order) the segment p -> q touches.

    The same set :func:`segment_free` checks and :func:`segment_max` reads; it may
    include voxels outside the grid.
    """
    p = np.asarray(p_m, dtype=np.float64)
    q = np.asarray(q_m, dtype=np.float64)
    u = np.abs((q - p) / occ.resolution)
    cap = int(4 * (np.ceil(u).sum() + 3))  # each crossing adds at most 7 voxels, at most one per unit per axis
    out = np.empty((7 * cap, 3), dtype=np.int64)
    n = _segment_voxels(occ, p, q, out)
    return out[:n].copy()
