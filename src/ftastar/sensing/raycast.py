"""Ray casting through a world's occupancy: the range of each ray to the first blocked voxel (compiled).

Two compiled walks, both Amanatides & Woo (1987) 3D DDAs in metres:

* :func:`cast_rays` -- what a sensor sees in the *truth*: each ray ``o + t d``
  (``d`` a unit vector, ``0 <= t <= max_range_m``) is walked with the same
  supercover rule as :func:`ftastar.world.validity.segment_voxels` (where the ray
  passes exactly through a voxel edge or corner, every voxel sharing it is
  visited), and its range is the ray's *entry distance* into the first blocked
  voxel: exact to the voxelised truth.  A ray starting inside a blocked voxel has
  range 0.  ``inf`` means nothing was hit within ``max_range_m``.
* :func:`walk_interior` -- the voxels a ray's *interior* crosses (no supercover: a ray
  through an edge enters neither side voxel), for the log-odds misses.

Outside the grid nothing is hit: unlike :mod:`ftastar.world.validity`, where a
point outside the grid is not free (a path must stay in the world), a sonar beam
leaving the world simply sees nothing there -- the world's edge is not an object.
A ray may start outside the grid and enter it; a walk stops as soon as it is
outside and moving away on some axis.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..numba_cache import key_cache_on_sources
from ..world.validity import Occupancy, inside, voxel_blocked

# the kernels inline world/validity.py's lookups: an edit there recompiles them
key_cache_on_sources(__file__, ("raycast.py", "../world/validity.py"))

#: Tolerance (in units of the ray's length) under which two boundary crossings count as one.
TIE_EPS = 1e-9


@njit(cache=True, inline="always")
def _hit(occ, i, j, k):
    """True if voxel (i, j, k) is inside the grid and blocked (outside: never a hit)."""
    return inside(occ, i, j, k) and voxel_blocked(occ, i, j, k)


@njit(cache=True, inline="always")
def _gone(cur, step, shape):
    """True if the walk is outside the grid on an axis and not moving back in."""
    for a in range(3):
        if cur[a] < 0 and step[a] <= 0:
            return True
        if cur[a] >= shape[a] and step[a] >= 0:
            return True
    return False


@njit(cache=True)
def _dda_init(origin, res, o, d, length, cur, end, step, tmax, tdelta):
    """The DDA's start: voxel of ``o``, voxel of the segment's end, steps and parametric distances per axis."""
    for a in range(3):
        u0 = (o[a] - origin[a]) / res[a]
        u1 = (o[a] + length * d[a] - origin[a]) / res[a]
        du = u1 - u0
        cur[a] = int(np.floor(u0))
        end[a] = int(np.floor(u1))
        if du > 0:
            step[a] = 1
            tmax[a] = (cur[a] + 1 - u0) / du
            tdelta[a] = 1.0 / du
        elif du < 0:
            step[a] = -1
            tmax[a] = (u0 - cur[a]) / -du
            tdelta[a] = -1.0 / du
        else:
            step[a] = 0
            tmax[a] = np.inf
            tdelta[a] = np.inf


@njit(cache=True)
def _cast(occ, o, d, length, out):
    """Supercover walk of ``o -> o + length d`` (metres); returns (entry distance or inf, voxels recorded).

    Visits exactly the voxels of :func:`ftastar.world.validity.segment_voxels` on that
    segment, in the same order, until the first blocked voxel inside the grid
    (recorded in ``out`` when it has rows).
    """
    origin = occ.origin
    res = occ.resolution
    shape = occ.shape
    cur = np.empty(3, dtype=np.int64)
    end = np.empty(3, dtype=np.int64)
    step = np.empty(3, dtype=np.int64)
    tmax = np.empty(3)
    tdelta = np.empty(3)
    _dda_init(origin, res, o, d, length, cur, end, step, tmax, tdelta)
    cap = out.shape[0]
    if cap > 0:
        out[0, 0] = cur[0]
        out[0, 1] = cur[1]
        out[0, 2] = cur[2]
    n_rec = 1
    if _hit(occ, cur[0], cur[1], cur[2]):
        return 0.0, n_rec
    n_steps = abs(end[0] - cur[0]) + abs(end[1] - cur[1]) + abs(end[2] - cur[2])
    eps = TIE_EPS
    it = 0
    while it < n_steps:
        if _gone(cur, step, shape):
            break
        tmin = min(tmax[0], min(tmax[1], tmax[2]))
        if tmin > 1.0 + eps:
            break
        ax0 = tmax[0] <= tmin + eps
        ax1 = tmax[1] <= tmin + eps
        ax2 = tmax[2] <= tmin + eps
        s0 = step[0] if ax0 else 0
        s1 = step[1] if ax1 else 0
        s2 = step[2] if ax2 else 0
        for a in range(0, (1 if s0 == 0 else 2)):
            for b in range(0, (1 if s1 == 0 else 2)):
                for c in range(0, (1 if s2 == 0 else 2)):
                    if a == 0 and b == 0 and c == 0:
                        continue
                    i = cur[0] + a * s0
                    j = cur[1] + b * s1
                    k = cur[2] + c * s2
                    if n_rec < cap:
                        out[n_rec, 0] = i
                        out[n_rec, 1] = j
                        out[n_rec, 2] = k
                    n_rec += 1
                    if _hit(occ, i, j, k):
                        return max(tmin, 0.0) * length, n_rec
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
    return np.inf, n_rec


@njit(cache=True)
def _cast_all(occ, origins, directions, max_range_m, out_ranges):
    no_rec = np.zeros((0, 3), dtype=np.int64)
    for n in range(origins.shape[0]):
        r, _ = _cast(occ, origins[n], directions[n], max_range_m, no_rec)
        out_ranges[n] = r


def _rays(origins, directions) -> tuple[np.ndarray, np.ndarray]:
    o = np.ascontiguousarray(np.atleast_2d(np.asarray(origins, dtype=np.float64)))
    d = np.ascontiguousarray(np.atleast_2d(np.asarray(directions, dtype=np.float64)))
    if o.shape[0] == 1 and d.shape[0] > 1:
        o = np.ascontiguousarray(np.broadcast_to(o, d.shape))
    if o.shape != d.shape or o.shape[1] != 3:
        raise ValueError(f"origins {o.shape} and directions {d.shape} must both be (N, 3)")
    return o, d


def cast_rays(occ: Occupancy, origins, directions, max_range_m: float) -> np.ndarray:
    """Range of each ray to the first blocked voxel of ``occ`` (one compiled call for all rays).

    Parameters
    ----------
    occ : Occupancy
        The world to look at (the truth: ``truth.occupancy``, built with inflation 0).
    origins : array_like, (N, 3) or (3,)
        Ray starts, metres (one row is shared by every ray).
    directions : array_like, (N, 3)
        Unit vectors in the world frame.
    max_range_m : float
        Length of each ray, metres.

    Returns
    -------
    ndarray, float64, (N,)
        The entry distance (metres) of each ray into the first blocked voxel inside the
        grid (0 when it starts in one); ``inf`` when nothing is hit within ``max_range_m``
        (outside the grid nothing is hit).
    """
    o, d = _rays(origins, directions)
    out = np.empty(o.shape[0], dtype=np.float64)
    if o.shape[0]:
        _cast_all(occ, o, d, float(max_range_m), out)
    return out


def _cap(d_row: np.ndarray, length: float, res: np.ndarray) -> int:
    """Upper bound on the voxels a supercover walk of ``length`` metres along ``d_row`` records."""
    u = np.abs(d_row) * length / res
    return int(7 * 4 * (np.ceil(u).sum() + 3))


def ray_voxels(occ: Occupancy, origin, direction, max_range_m: float) -> tuple[np.ndarray, float]:
    """The voxels one ray visits up to and including its first blocked voxel, and its range.

    Parameters
    ----------
    occ : Occupancy
    origin, direction : array_like, (3,)
        Start (metres) and unit direction.
    max_range_m : float

    Returns
    -------
    voxels : ndarray, int64, (M, 3)
        In walk order (the same order as :func:`ftastar.world.validity.segment_voxels`);
        may include voxels outside the grid.
    range_m : float
        As :func:`cast_rays`.
    """
    o, d = _rays(origin, direction)
    out = np.empty((_cap(d[0], float(max_range_m), occ.resolution), 3), dtype=np.int64)
    r, n = _cast(occ, o[0], d[0], float(max_range_m), out)
    return out[:min(n, len(out))].copy(), float(r)


@njit(cache=True)
def walk_interior(origin, res, shape, o, d, length, out, n_out):
    """Voxels inside the grid whose interior the segment ``o -> o + length d`` crosses, appended to ``out``.

    Plain DDA (ties step every tied axis at once: a ray through an edge or a corner
    enters neither side voxel).  Returns the new count (capped at ``out``'s rows).
    """
    cur = np.empty(3, dtype=np.int64)
    end = np.empty(3, dtype=np.int64)
    step = np.empty(3, dtype=np.int64)
    tmax = np.empty(3)
    tdelta = np.empty(3)
    _dda_init(origin, res, o, d, length, cur, end, step, tmax, tdelta)
    cap = out.shape[0]
    n_steps = abs(end[0] - cur[0]) + abs(end[1] - cur[1]) + abs(end[2] - cur[2])
    it = 0
    while True:
        if 0 <= cur[0] < shape[0] and 0 <= cur[1] < shape[1] and 0 <= cur[2] < shape[2]:
            if n_out < cap:
                out[n_out, 0] = cur[0]
                out[n_out, 1] = cur[1]
                out[n_out, 2] = cur[2]
                n_out += 1
        elif _gone(cur, step, shape):
            break
        if it >= n_steps:
            break
        tmin = min(tmax[0], min(tmax[1], tmax[2]))
        if tmin > 1.0 + TIE_EPS:
            break
        for a in range(3):
            if tmax[a] <= tmin + TIE_EPS:
                cur[a] += step[a]
                tmax[a] += tdelta[a]
                it += 1
    return n_out
