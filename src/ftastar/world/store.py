"""The block store: a world's inflated occupancy in 16^3 blocks, built from its description.

Layout (shared with :class:`~ftastar.world.validity.Occupancy`): tiled coordinates
``t = voxel index + 1`` (the dense layout's padding layer is ``t = 0`` and
``t = n + 1``) cut into blocks of :data:`BLOCK_EDGE`^3 voxels; a dense coarse index
``slot[bx, by, bz]`` (int32) says, per block, where its voxels are stored or that it
is uniform (:data:`~ftastar.world.validity.EMPTY`, ``FULL``, ``EMPTY_EDGE``).  A
10 km x 10 km x 200 m world at 1 m has 625 x 625 x 14 blocks: 22 MB of index.

What is stored: only the blocks where an obstacle's inflated surface or the
seabed's safe-altitude surface passes (cost follows the surfaces, not the
volume).  A block is computed exactly as the dense rasterization computes its
voxels -- the same voxel centres, the same signed distances, the same comparisons
(docs/decisions.md D3, D4) -- so the two layouts agree bit for bit
(tests/test_store.py).  Blocks that turn out uniform are folded into sentinels.

Lifetime: built once with the world (``world.occupancy``); the per-query search
state and the lazily filled fields live in the same block layout but are owned by
the search space (:mod:`ftastar.search.space`) and the field
(:mod:`ftastar.fields.safety`).
"""

from __future__ import annotations

import math

import numpy as np

from .grid import VoxelGrid
from .obstacles import iter_blocks
from .validity import EMPTY, EMPTY_EDGE, FULL, FieldView, Occupancy, dense_field_view, need_array

#: Voxels per block edge of the sparse layout (4096 voxels a block).
BLOCK_EDGE = 16

#: Bytes per block of the coarse indices (occupancy, search and field slots, int32) and their build.
INDEX_BYTES_PER_BLOCK = 24


def block_counts(grid: VoxelGrid, edge: int = BLOCK_EDGE) -> tuple[int, int, int]:
    """Blocks per axis covering the tiled coordinates ``0 .. n + 1``."""
    return tuple(int(math.ceil((int(n) + 2) / edge)) for n in grid.shape)  # type: ignore[return-value]


def _edge_flags(n: int, nb: int, edge: int) -> np.ndarray:
    """Per block along one axis: True if it holds a tiled coordinate outside ``1 .. n``."""
    b = np.arange(nb)
    return (b == 0) | ((b + 1) * edge - 1 >= n + 1)


class _Builder:
    """Accumulates stored blocks (growable) while the world's parts are rasterized."""

    def __init__(self, grid: VoxelGrid, edge: int):
        self.grid = grid
        self.edge = edge
        self.nb = block_counts(grid, edge)
        self.bv = edge**3
        ex, ey, ez = (_edge_flags(int(n), nb, edge) for n, nb in zip(grid.shape, self.nb))
        on_edge = ex[:, None, None] | ey[None, :, None] | ez[None, None, :]
        self.slot = np.where(on_edge, EMPTY_EDGE, EMPTY).astype(np.int32).reshape(-1)
        self.data = np.zeros((0, self.bv), dtype=np.uint8)
        self.on_edge = np.zeros(0, dtype=bool)  # per slot: the block holds voxels outside the grid
        self.used = 0

    def block_coords(self, bids: np.ndarray) -> np.ndarray:
        """(n, 3) block coordinates of flat block ids."""
        return np.stack(np.unravel_index(bids, self.nb), axis=-1).astype(np.int64)

    def outside_template(self, bids: np.ndarray) -> np.ndarray:
        """(n, BV) uint8: 1 at the voxels of each block outside the grid."""
        e = self.edge
        bc = self.block_coords(bids)
        loc = np.arange(e)
        out = np.zeros((len(bids), e, e, e), dtype=bool)
        for a, n in enumerate(self.grid.shape):
            t = bc[:, a, None] * e + loc[None, :]  # (n, e) tiled coordinate along axis a
            bad = (t < 1) | (t > int(n))
            shape = [len(bids), 1, 1, 1]
            shape[a + 1] = e
            out |= bad.reshape(shape)
        return out.reshape(len(bids), -1).astype(np.uint8)

    def slots_for(self, bids: np.ndarray) -> np.ndarray:
        """Slots of the given (unique) blocks, allocating stored blocks for uniform-free ones.

        A FULL block gets no slot (-1 returned): nothing can be added to it.
        """
        s = self.slot[bids]
        new = (s == EMPTY) | (s == EMPTY_EDGE)
        if new.any():
            nb = bids[new]
            edge = s[new] == EMPTY_EDGE
            need = self.used + len(nb)
            if need > len(self.data):
                cap = max(need, 2 * len(self.data), 64)
                grown = np.zeros((cap, self.bv), dtype=np.uint8)
                grown[: self.used] = self.data[: self.used]
                self.data = grown
                self.on_edge = np.concatenate([self.on_edge[: self.used], np.zeros(cap - self.used, dtype=bool)])
            ids = np.arange(self.used, need, dtype=np.int32)
            self.data[ids] = 0
            if edge.any():
                self.data[ids[edge]] = self.outside_template(nb[edge])
            self.on_edge[ids] = edge
            self.slot[nb] = ids
            self.used = need
            s = self.slot[bids]
        return np.where(s >= 0, s, -1)

    def add_hits(self, lo_vox: np.ndarray, hit: np.ndarray) -> None:
        """OR a boolean voxel box (lower corner ``lo_vox``, voxel indices) into the blocks."""
        e = self.edge
        t0 = np.asarray(lo_vox, dtype=np.int64) + 1
        a0 = (t0 // e) * e
        t1 = t0 + np.asarray(hit.shape)
        a1 = -(-t1 // e) * e
        box = np.zeros(tuple(a1 - a0), dtype=bool)
        o = t0 - a0
        box[o[0]:o[0] + hit.shape[0], o[1]:o[1] + hit.shape[1], o[2]:o[2] + hit.shape[2]] = hit
        n = (a1 - a0) // e
        blocks = box.reshape(n[0], e, n[1], e, n[2], e).transpose(0, 2, 4, 1, 3, 5).reshape(-1, self.bv)
        any_hit = blocks.any(axis=1)
        if not any_hit.any():
            return
        b0 = a0 // e
        ix, iy, iz = np.unravel_index(np.nonzero(any_hit)[0], tuple(n))
        bids = np.ravel_multi_index((ix + b0[0], iy + b0[1], iz + b0[2]), self.nb)
        slots = self.slots_for(bids)
        keep = slots >= 0
        self.data[slots[keep]] |= blocks[any_hit][keep].astype(np.uint8)

    def set_full(self, bids: np.ndarray) -> None:
        self.slot[bids] = FULL

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """Fold uniform stored blocks into sentinels; returns (slot table, flat data)."""
        data = self.data[: self.used]
        owner = np.full(self.used, -1, dtype=np.int64)
        stored = np.nonzero(self.slot >= 0)[0]
        owner[self.slot[stored]] = stored
        full = data.all(axis=1)
        on_edge = self.on_edge[: self.used]
        empty = np.asarray(~data.any(axis=1))  # interior blocks: all free
        if on_edge.any():
            e_ids = np.nonzero(on_edge)[0]
            empty[e_ids] = (data[e_ids] == self.outside_template(owner[e_ids])).all(axis=1)
        keep = ~(full | empty)
        self.slot[owner[full]] = FULL
        self.slot[owner[empty & ~full]] = np.where(on_edge[empty & ~full], EMPTY_EDGE, EMPTY)
        new_ids = np.cumsum(keep) - 1
        self.slot[owner[keep]] = new_ids[keep].astype(np.int32)
        return self.slot, np.ascontiguousarray(data[keep]).reshape(-1)


def _obstacle_blocks(b: _Builder, obstacles, inflate_m: float) -> None:
    grid = b.grid
    for ob in obstacles:
        lo, hi = ob.aabb()
        for sl, xs, ys, zs in iter_blocks(grid, lo - inflate_m, hi + inflate_m):
            hit = ob.signed_distance(xs, ys, zs) <= inflate_m
            b.add_hits(np.array([s.start for s in sl]), np.broadcast_to(hit, tuple(s.stop - s.start for s in sl)))


def _terrain_blocks(b: _Builder, terrain, clearance_m: float) -> None:
    """The seabed's blocks, with :meth:`Terrain.rasterize`'s ``raw=False`` rule, per block column."""
    grid = b.grid
    e = b.edge
    nx, ny, nz = (int(v) for v in grid.shape)
    dz = float(grid.resolution[2])
    zb = grid.origin[2] + np.arange(nz) * dz
    zt = zb + dz
    xe = grid.origin[0] + np.arange(nx + 1) * grid.resolution[0]
    ye = grid.origin[1] + np.arange(ny + 1) * grid.resolution[1]
    M, land = terrain.footprint_max(xe, ye)
    thr = M + terrain.min_altitude_m + float(clearance_m)
    tol = 1e-9 * dz
    zmask = (zt > -terrain.min_depth_m + tol) | (zb < -terrain.max_depth_m - tol)
    NBX, NBY, NBZ = b.nb
    # per-column extremes over each block column's inside voxels (tiled -> voxel = t - 1)
    pad_thr_lo = np.full((NBX * e, NBY * e), np.inf)
    pad_thr_hi = np.full((NBX * e, NBY * e), -np.inf)
    pad_land = np.zeros((NBX * e, NBY * e), dtype=bool)
    pad_thr_lo[1:nx + 1, 1:ny + 1] = thr
    pad_thr_hi[1:nx + 1, 1:ny + 1] = thr
    pad_land[1:nx + 1, 1:ny + 1] = land
    inside_col = np.zeros((NBX * e, NBY * e), dtype=bool)
    inside_col[1:nx + 1, 1:ny + 1] = True
    col = (NBX, e, NBY, e)
    t_lo = np.asarray(pad_thr_lo.reshape(col).min(axis=(1, 3)))
    t_hi = np.asarray(pad_thr_hi.reshape(col).max(axis=(1, 3)))
    l_any = np.asarray(pad_land.reshape(col).any(axis=(1, 3)))
    l_all = np.asarray((pad_land | ~inside_col).reshape(col).all(axis=(1, 3)))
    # per block layer: bottom of its lowest and highest inside voxel, zmask any / all
    pz_lo = np.full(NBZ * e, np.inf)
    pz_hi = np.full(NBZ * e, -np.inf)
    pz_lo[1:nz + 1] = zb
    pz_hi[1:nz + 1] = zb
    pzm = np.zeros(NBZ * e, dtype=bool)
    pzm[1:nz + 1] = zmask
    inside_z = np.zeros(NBZ * e, dtype=bool)
    inside_z[1:nz + 1] = True
    zlo = pz_lo.reshape(NBZ, e).min(axis=1)
    zhi = pz_hi.reshape(NBZ, e).max(axis=1)
    zm_any = np.asarray(pzm.reshape(NBZ, e).any(axis=1))
    zm_all = np.asarray((pzm | ~inside_z).reshape(NBZ, e).all(axis=1))
    # a voxel is blocked iff zb < thr or land or zmask
    empty = (~l_any)[:, :, None] & (zlo[None, None, :] >= t_hi[:, :, None]) & (~zm_any)[None, None, :]
    full = l_all[:, :, None] | (zhi[None, None, :] < t_lo[:, :, None]) | zm_all[None, None, :]
    mixed = ~(empty | full)
    b.set_full(np.nonzero(full.reshape(-1) & ~mixed.reshape(-1))[0])
    bids = np.nonzero(mixed.reshape(-1))[0]
    thr_p = np.zeros((NBX * e, NBY * e))
    thr_p[1:nx + 1, 1:ny + 1] = thr
    zb_p = np.zeros(NBZ * e)
    zb_p[1:nz + 1] = zb
    loc = np.arange(e)
    for c0 in range(0, len(bids), 2048):
        chunk = bids[c0:c0 + 2048]
        bc = b.block_coords(chunk)
        ti = bc[:, 0, None] * e + loc  # (n, e) tiled x
        tj = bc[:, 1, None] * e + loc
        tk = bc[:, 2, None] * e + loc
        th = thr_p[ti[:, :, None], tj[:, None, :]]  # (n, e, e)
        ld = pad_land[ti[:, :, None], tj[:, None, :]]
        z = zb_p[tk]  # (n, e)
        zmk = pzm[tk]
        hit = (z[:, None, None, :] < th[:, :, :, None]) | ld[:, :, :, None] | zmk[:, None, None, :]
        slots = b.slots_for(chunk)
        keep = slots >= 0
        b.data[slots[keep]] |= hit.reshape(len(chunk), -1)[keep].astype(np.uint8)


def build_block_occupancy(grid: VoxelGrid, obstacles, inflate_m: float, terrain=None,
                          terrain_clearance_m: float = 0.0, edge: int = BLOCK_EDGE) -> Occupancy:
    """The sparse :class:`~ftastar.world.validity.Occupancy` of a world's description.

    Parameters
    ----------
    grid : VoxelGrid
    obstacles : list of Obstacle
        Analytic primitives; a voxel is blocked where its centre's signed distance is
        ``<= inflate_m`` (metres).
    inflate_m : float
        Obstacle growth, metres (:func:`ftastar.world.world.inflation_radius`).
    terrain : Terrain, optional
        Blocks voxels whose bottom face is below the footprint's highest seabed +
        minimum altitude + ``terrain_clearance_m`` (and the depth bounds).
    edge : int
        Voxels per block edge.
    """
    b = _Builder(grid, edge)
    if terrain is not None:
        _terrain_blocks(b, terrain, terrain_clearance_m)
    _obstacle_blocks(b, obstacles, inflate_m)
    slot, data = b.finish()
    nx, ny, nz = (int(v) for v in grid.shape)
    return Occupancy(slot, data, (nx, ny, nz), np.ascontiguousarray(grid.origin, dtype=np.float64),
                     np.ascontiguousarray(grid.resolution, dtype=np.float64), (edge, edge, edge),
                     tuple(int(v) for v in b.nb))  # type: ignore[arg-type]


def _scatter_blocks(occ: Occupancy, grid: VoxelGrid, slot: np.ndarray, data: np.ndarray, dtype,
                    full_value=None) -> np.ndarray:
    """Stored blocks (``slot >= 0``) placed in a padded dense array; ``FULL`` blocks get ``full_value``."""
    e = occ.block[0]
    nb = occ.nblocks
    slot = slot.reshape(nb)
    out = np.zeros((nb[0] * e, nb[1] * e, nb[2] * e), dtype=dtype)
    view = out.reshape(nb[0], e, nb[1], e, nb[2], e).transpose(0, 2, 4, 1, 3, 5)  # (bx, by, bz, lx, ly, lz)
    if full_value is not None:
        view[slot == FULL] = full_value
    stored = np.nonzero(slot >= 0)
    view[stored] = data.reshape(-1, e, e, e)[slot[stored]]
    px, py, pz = grid.padded_shape
    return np.ascontiguousarray(out[:px, :py, :pz])


def dense_from_blocks(occ: Occupancy, grid: VoxelGrid) -> np.ndarray:
    """The padded dense uint8 array of an occupancy (for oracles, plots and small worlds)."""
    if occ.nblocks == (1, 1, 1):
        return occ.data.reshape(grid.padded_shape)
    dense = _scatter_blocks(occ, grid, occ.slot, occ.data, np.uint8, full_value=1)
    # the padding layer is blocked in both layouts (EMPTY_EDGE blocks do not store it)
    dense[0] = 1
    dense[-1] = 1
    dense[:, 0] = 1
    dense[:, -1] = 1
    dense[:, :, 0] = 1
    dense[:, :, -1] = 1
    return dense


def blocks_of_dense(occ: Occupancy, grid: VoxelGrid, padded: np.ndarray) -> FieldView:
    """A padded dense per-voxel float32 array in the blocks of ``occ`` (every block filled)."""
    if occ.nblocks == (1, 1, 1):
        return dense_field_view(padded)
    e = occ.block[0]
    nb = occ.nblocks
    full = np.zeros((nb[0] * e, nb[1] * e, nb[2] * e), dtype=np.float32)
    px, py, pz = grid.padded_shape
    full[:px, :py, :pz] = padded
    data = np.ascontiguousarray(full.reshape(nb[0], e, nb[1], e, nb[2], e).transpose(0, 2, 4, 1, 3, 5)).reshape(-1)
    return FieldView(np.arange(nb[0] * nb[1] * nb[2], dtype=np.int32), data, need_array())


def dense_field_from_blocks(occ: Occupancy, grid: VoxelGrid, view: FieldView) -> np.ndarray:
    """The padded dense float32 array of a block field (unfilled and zero blocks read 0)."""
    if occ.nblocks == (1, 1, 1):
        return view.data.reshape(grid.padded_shape)
    return _scatter_blocks(occ, grid, view.slot, view.data, np.float32)


def stored_bytes(occ: Occupancy) -> int:
    """Bytes the occupancy holds (index + stored blocks)."""
    return int(occ.slot.nbytes + occ.data.nbytes)


def free_voxel_count(occ: Occupancy) -> int:
    """Free voxels inside the grid."""
    if occ.nblocks == (1, 1, 1):
        return int(occ.data.size - np.count_nonzero(occ.data))
    nx, ny, nz = occ.shape
    e = occ.block[0]
    nb = occ.nblocks
    # inside voxels per block
    per_axis = []
    for n, k in zip((nx, ny, nz), nb):
        lo = np.arange(k) * e
        per_axis.append(np.clip(np.minimum(lo + e, n + 1) - np.maximum(lo, 1), 0, None))
    inside = (per_axis[0][:, None, None] * per_axis[1][None, :, None] * per_axis[2][None, None, :]).reshape(-1)
    slot = occ.slot
    free = int(inside[(slot == EMPTY) | (slot == EMPTY_EDGE)].sum())
    stored = np.nonzero(slot >= 0)[0]
    if len(stored):
        d = occ.data.reshape(-1, e**3)[slot[stored]]
        free += int((d == 0).sum())
    return free
