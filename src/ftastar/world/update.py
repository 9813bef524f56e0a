"""Map updates per block: rebuild the occupancy and reset the safety field only where the map changed.

The vehicle's map is a :class:`~ftastar.world.world.World` whose obstacle list grows (or
changes) as the sonar finds things.  After the caller has changed ``world.obstacles`` so
that every obstacle added, removed or moved lies inside the metre box ``[lo_m, hi_m]``
(so signed distances changed only there), :func:`apply_map_change`

* recomputes the occupancy of exactly the blocks that intersect the box grown by the
  inflation radius (and the voxel half-diagonal), from the world's description, with the
  same voxel centres, signed distances and comparisons as a fresh :func:`build_world`
  (docs/decisions.md D3, D4), so the result equals a fresh build bit for bit; a block may
  go from uniform-free to mixed or full, so the stored-block pool may grow and
  ``world.occupancy`` is replaced by a new value object (the dense layout is updated in
  place: its data is the padded array itself);
* resets to unfilled the safety-field blocks within the field's cut-off distance of the
  box (``world.caches.safety_field``; the next search fills them again on demand; a dense
  field is recomputed there at once);
* drops ``world.caches.goal_heuristic`` and ``free_fraction``, keeps ``current_samples``,
  and points every cached search space at the new occupancy (their per-block state slots
  stay valid: the block layout does not change).

It never visits the rest of the world.  Voxel-map worlds (dense data with a distance
transform) are not supported.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from .grid import VoxelGrid
from .obstacles import iter_blocks, voxel_range
from .validity import EMPTY, EMPTY_EDGE, FULL, Occupancy

__all__ = ["MapChange", "apply_map_change", "change_box_of"]


class MapChange(NamedTuple):
    """What :func:`apply_map_change` changed (voxel boxes are ``lo .. hi - 1``, int64 (3,), clipped to the grid).

    Attributes
    ----------
    occ_lo_vox, occ_hi_vox : ndarray
        The voxel box whose inflated occupancy may have changed.
    field_lo_vox, field_hi_vox : ndarray
        The voxel box whose safety field may have changed (the occupancy box grown by the
        field's cut-off distance; equal to the occupancy box when no field is cached).
    blocks_rebuilt : int
        Occupancy blocks recomputed (the dense layout counts as one).
    field_blocks_reset : int
        Field blocks updated in place (obstacles appended), set back to unfilled (other changes),
        or recomputed (a dense field counts as one).
    time_s : float
        Wall time of the update, seconds.
    """

    occ_lo_vox: np.ndarray
    occ_hi_vox: np.ndarray
    field_lo_vox: np.ndarray
    field_hi_vox: np.ndarray
    blocks_rebuilt: int
    field_blocks_reset: int
    time_s: float


def change_box_of(obstacles) -> tuple[np.ndarray, np.ndarray]:
    """The metre box ``(lo, hi)`` spanned by the bounding boxes of the given obstacles."""
    boxes = [ob.aabb() for ob in obstacles]
    if not boxes:
        raise ValueError("change_box_of needs at least one obstacle")
    lo = np.min([np.asarray(b[0], dtype=np.float64) for b in boxes], axis=0)
    hi = np.max([np.asarray(b[1], dtype=np.float64) for b in boxes], axis=0)
    return lo, hi


# ------------------------------------------------------------------ the world's description on a window
def _terrain_window(world, w_lo: np.ndarray, w_hi: np.ndarray, raw: bool) -> np.ndarray:
    """The seabed's voxels of the window, with :meth:`Terrain.rasterize`'s rule (bool, window shape)."""
    grid: VoxelGrid = world.grid
    t = world.terrain
    dz = float(grid.resolution[2])
    zb = grid.origin[2] + np.arange(int(grid.shape[2])) * dz
    zb = zb[w_lo[2]:w_hi[2]]
    zt = zb + dz
    if raw:
        xc = grid.axis_centres(0, int(w_lo[0]), int(w_hi[0]))[:, None]
        yc = grid.axis_centres(1, int(w_lo[1]), int(w_hi[1]))[None, :]
        X, Y = np.broadcast_arrays(xc, yc)
        thr = t.bathy.reference(X, Y)
        land = t.bathy.land_at(X, Y)
        zcmp = zb + 0.5 * dz
        zmask = np.zeros(len(zb), dtype=bool)
    else:
        xe = (grid.origin[0] + np.arange(int(grid.shape[0]) + 1) * grid.resolution[0])[w_lo[0]:w_hi[0] + 1]
        ye = (grid.origin[1] + np.arange(int(grid.shape[1]) + 1) * grid.resolution[1])[w_lo[1]:w_hi[1] + 1]
        M, land = t.footprint_max(xe, ye)
        thr = M + t.min_altitude_m + float(world.terrain_clearance_m)
        zcmp = zb
        tol = 1e-9 * dz
        zmask = (zt > -t.min_depth_m + tol) | (zb < -t.max_depth_m - tol)
    return (zcmp[None, None, :] < thr[:, :, None]) | land[:, :, None] | zmask[None, None, :]


def _window_blocked(world, w_lo: np.ndarray, w_hi: np.ndarray, inflate_m: float, raw: bool = False) -> np.ndarray:
    """Blocked voxels of the voxel window ``w_lo .. w_hi - 1`` from the world's description (bool)."""
    shape = tuple(int(v) for v in (w_hi - w_lo))
    hit = np.zeros(shape, dtype=bool)
    if min(shape) <= 0:
        return hit
    if world.terrain is not None:
        hit |= _terrain_window(world, w_lo, w_hi, raw)
    for ob in world.obstacles:
        fast = getattr(ob, "within_window", None)
        if fast is not None:  # a voxel set stamps its offset ball (sensing.SensedVoxels): the same test, cheaper
            hit |= fast(w_lo, w_hi, inflate_m)
            continue
        lo, hi = ob.aabb()
        for sl, xs, ys, zs in iter_blocks(world.grid, lo - inflate_m, hi + inflate_m, window=(w_lo, w_hi)):
            h = ob.signed_distance(xs, ys, zs) <= inflate_m
            loc = tuple(slice(s.start - int(o), s.stop - int(o)) for s, o in zip(sl, w_lo))
            hit[loc] |= np.broadcast_to(h, tuple(s.stop - s.start for s in sl))
    return hit


# ------------------------------------------------------------------ occupancy
def _rebuild_sparse(world, b_lo: np.ndarray, b_hi: np.ndarray) -> tuple[Occupancy, int]:
    """The occupancy with the blocks ``b_lo .. b_hi - 1`` recomputed; (new occupancy, blocks rebuilt)."""
    occ: Occupancy = world.occupancy
    e = int(occ.block[0])
    shape = np.asarray(occ.shape, dtype=np.int64)
    n = b_hi - b_lo
    # the block box in tiled coordinates; voxels = tiled - 1, those outside the grid stay blocked
    t_lo = b_lo * e
    w_lo = np.maximum(t_lo - 1, 0)
    w_hi = np.minimum(b_hi * e - 1, shape)
    box = np.ones(tuple(int(v) for v in n * e), dtype=bool)
    hit = _window_blocked(world, w_lo, w_hi, float(world.inflation_m))
    o = w_lo + 1 - t_lo
    box[o[0]:o[0] + hit.shape[0], o[1]:o[1] + hit.shape[1], o[2]:o[2] + hit.shape[2]] = hit
    bv = e**3
    blocks = box.reshape(n[0], e, n[1], e, n[2], e).transpose(0, 2, 4, 1, 3, 5).reshape(-1, bv)
    ib = np.stack(np.unravel_index(np.arange(int(n.prod())), tuple(int(v) for v in n)), axis=-1) + b_lo
    bids = np.ravel_multi_index(tuple(ib.T), occ.nblocks)
    # a block holds voxels outside the grid iff its tiled range leaves 1 .. n on some axis
    t0 = ib * e
    on_edge = np.any((t0 < 1) | (t0 + e - 1 > shape), axis=1)
    full = blocks.all(axis=1)
    # free inside the grid: every voxel inside is free (the outside ones are blocked by construction)
    inside = np.zeros((len(bids), bv), dtype=bool)
    if on_edge.any():
        loc = np.arange(e)
        ins = np.ones((int(on_edge.sum()), e, e, e), dtype=bool)
        for a in range(3):
            t = t0[on_edge, a, None] + loc[None, :]
            ok = (t >= 1) & (t <= shape[a])
            s = [ins.shape[0], 1, 1, 1]
            s[a + 1] = e
            ins &= ok.reshape(s)
        inside[on_edge] = ins.reshape(-1, bv)
    inside[~on_edge] = True
    empty = ~np.any(blocks & inside, axis=1)
    mixed = ~(full | empty)
    slot = occ.slot.copy()
    old = slot[bids]
    reuse = mixed & (old >= 0)
    new = mixed & (old < 0)
    k = int(new.sum())
    data = occ.data.reshape(-1, bv)
    used = data.shape[0]
    # the slots of blocks that stop being stored are reused by blocks that start being stored
    freed = list(old[~mixed & (old >= 0)])
    n_reuse = min(len(freed), k)
    new_slots = np.concatenate([np.asarray(freed[:n_reuse], dtype=np.int32),
                                np.arange(used, used + k - n_reuse, dtype=np.int32)])
    data = np.concatenate([data, np.zeros((k - n_reuse, bv), dtype=np.uint8)]) if k > n_reuse else data.copy()
    data[old[reuse]] = blocks[reuse]
    data[new_slots] = blocks[new]
    slot[bids[reuse]] = old[reuse]
    slot[bids[new]] = new_slots
    slot[bids[full]] = FULL
    em = empty & ~full
    slot[bids[em]] = np.where(on_edge[em], EMPTY_EDGE, EMPTY)
    if len(freed) > n_reuse:
        # compact: move the last stored blocks into the remaining holes so the pool holds no dead block
        holes = sorted(int(s) for s in freed[n_reuse:])
        owner = np.full(data.shape[0], -1, dtype=np.int64)
        stored = np.nonzero(slot >= 0)[0]
        owner[slot[stored]] = stored
        last = data.shape[0] - 1
        for h in holes:
            while last > h and owner[last] < 0:
                last -= 1
            if last <= h:
                break
            data[h] = data[last]
            slot[owner[last]] = h
            owner[h] = owner[last]
            owner[last] = -1
            last -= 1
        keep = int(np.max(slot[slot >= 0]) + 1) if np.any(slot >= 0) else 0
        data = data[:keep]
    new_occ = occ._replace(slot=slot, data=np.ascontiguousarray(data).reshape(-1))
    return new_occ, int(len(bids))


def _rebuild_dense(world, w_lo: np.ndarray, w_hi: np.ndarray) -> None:
    """Recompute the dense layout's voxels ``w_lo .. w_hi - 1`` (raw and inflated arrays, in place)."""
    sl = tuple(slice(int(a) + 1, int(b) + 1) for a, b in zip(w_lo, w_hi))  # padded indices
    raw_arr = world._blocked_raw
    blk = world._blocked
    if raw_arr is not None:
        raw = _window_blocked(world, w_lo, w_hi, 0.0, raw=True)
        raw_arr[sl] = raw
    infl = float(world.inflation_m)
    if blk is not None and blk is not raw_arr:
        # the dense build's inflated array is the raw one with the inflated obstacles and the seabed rule on top
        inflated = _window_blocked(world, w_lo, w_hi, 0.0, raw=True)
        inflated |= _window_blocked(world, w_lo, w_hi, infl, raw=False)
        blk[sl] = inflated


def _reset_field(world, f_lo: np.ndarray, f_hi: np.ndarray) -> int:
    """Reset (sparse) or recompute (dense) the cached safety field over the voxel box; blocks touched.

    The field (:class:`ftastar.fields.SafetyField`, a layer above the world) is reached through
    its ``invalidate_box`` hook, so this module imports nothing from ``fields``.
    """
    fld = world.caches.safety_field
    hook = getattr(fld, "invalidate_box", None)
    return int(hook(f_lo, f_hi)) if hook is not None else 0


def apply_map_change(world, lo_m, hi_m) -> MapChange:
    """Bring a world's occupancy and cached field up to date after its obstacle list changed in a box.

    Parameters
    ----------
    world : World
        The vehicle's map; the caller has already changed ``world.obstacles`` so that
        signed distances changed only for points whose nearest surface lies in the box
        (every obstacle added, removed or moved lies inside it).
    lo_m, hi_m : array_like, shape (3,)
        The box's lower and upper corners, metres (world frame).

    Returns
    -------
    MapChange
        The voxel boxes whose occupancy and field may have changed, the block counts and
        the time taken.
    """
    t0 = time.perf_counter()
    if world.voxel_map is not None:
        raise ValueError("map updates of a voxel-map world are not supported")
    grid: VoxelGrid = world.grid
    lo = np.asarray(lo_m, dtype=np.float64).reshape(3)
    hi = np.asarray(hi_m, dtype=np.float64).reshape(3)
    grow = float(world.inflation_m) + grid.voxel_half_diagonal_m
    o_lo, o_hi = voxel_range(grid, lo - grow, hi + grow)
    occ: Occupancy = world.occupancy
    rebuilt = 0
    if np.all(o_hi > o_lo):
        if occ.nblocks == (1, 1, 1):
            _rebuild_dense(world, o_lo, o_hi)
            rebuilt = 1
        else:
            e = np.asarray(occ.block, dtype=np.int64)
            b_lo = (o_lo + 1) // e
            b_hi = (o_hi + 1 - 1) // e + 1
            world.occupancy, rebuilt = _rebuild_sparse(world, b_lo, b_hi)
            world._blocked = None  # dense copies of a sparse world are rebuilt on next use
            world._blocked_raw = None
    fld = world.caches.safety_field
    cut = float(getattr(fld, "cutoff_m", 0.0)) if fld is not None else 0.0
    f_lo, f_hi = voxel_range(grid, lo - grow - cut, hi + grow + cut) if fld is not None else (o_lo, o_hi)
    reset = _reset_field(world, f_lo, f_hi) if np.all(f_hi > f_lo) else 0
    world.caches.goal_heuristic = None
    world.caches.free_fraction = None
    for sp in world.caches.search_spaces.values():
        sp.occupancy = world.occupancy
    return MapChange(o_lo, o_hi, f_lo, f_hi, int(rebuilt), int(reset), time.perf_counter() - t0)
