"""The sensed map: a sparse log-odds occupancy grid (16^3 blocks allocated where beams went) fed by pings.

Per ping (OctoMap's rule, Hornung et al. 2013): every voxel an echo lands in gets
``l_hit`` once; every other voxel whose interior a beam crosses before its echo
(up to the measured range less half a voxel) or, without an echo, up to the
maximum range gets ``l_miss`` once; values are clamped to ``[l_min, l_max]``.
Dropped or blanked beams (``nan`` ranges) change nothing.  A voxel *becomes
occupied* when its value reaches ``l_occ`` and *leaves* the occupied state when
it falls below ``l_free`` (hysteresis), and :meth:`LogOddsMap.integrate` returns
exactly those transitions (:class:`MapDelta`) for the map update of the prior
world.

Memory: a dense coarse index (int32 per 16^3 block, as the block store's) and a
pool of allocated blocks (float32 log-odds and a uint8 state, 20 KB a block);
a block is allocated the first time a beam touches one of its voxels.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..world.grid import VoxelGrid
from .raycast import walk_interior
from .sonar import Ping

#: Voxels per block edge of the log-odds map.
LOGODDS_BLOCK = 16
_BV = LOGODDS_BLOCK**3
#: Tolerance on the occupancy threshold (float32 sums of l_hit reach exact multiples).
THRESHOLD_EPS = 1e-6
#: An echo point is moved this fraction of half a voxel along its beam before its voxel is taken.
HIT_NUDGE = 1e-6


def sorted_unique(a: np.ndarray) -> np.ndarray:
    """The distinct values of a 1-D integer array, ascending (sort-based: faster here than ``np.unique``'s hash)."""
    b = np.sort(a)
    if len(b) < 2:
        return b
    return b[np.r_[True, b[1:] != b[:-1]]]


class MapDelta(NamedTuple):
    """What one :meth:`LogOddsMap.integrate` changed.

    Attributes
    ----------
    occupied : ndarray, int64, (K, 3)
        Voxels that became occupied.
    freed : ndarray, int64, (M, 3)
        Voxels that left the occupied state.
    lo_m, hi_m : ndarray, float64, (3,)
        The metre box of the voxels of both lists (their outer faces); ``lo_m = +inf``,
        ``hi_m = -inf`` when nothing changed.
    cleared : ndarray, int64, (C, 3)
        Voxels whose log-odds fell to ``l_clear`` or below in this update (confidently free:
        the evidence that refutes a prior map's obstacle there; not part of the box).
    """

    occupied: np.ndarray
    freed: np.ndarray
    lo_m: np.ndarray
    hi_m: np.ndarray
    cleared: np.ndarray = np.zeros((0, 3), dtype=np.int64)

    @property
    def empty(self) -> bool:
        """True when no voxel changed state."""
        return len(self.occupied) == 0 and len(self.freed) == 0


@njit(cache=True)
def _beam_voxels(origin, res, shape, o, dirs, free_len, hit_pt, has_hit, miss_out, hit_out, hit_beam):
    """Per beam: the interior voxels up to ``free_len`` (misses) and the voxel of its echo (hits, and their beams)."""
    n_miss = 0
    n_hit = 0
    for b in range(dirs.shape[0]):
        if free_len[b] > 0.0:
            n_miss = walk_interior(origin, res, shape, o, dirs[b], free_len[b], miss_out, n_miss)
        if has_hit[b]:
            ok = True
            for a in range(3):
                v = int(np.floor((hit_pt[b, a] - origin[a]) / res[a]))
                if v < 0 or v >= shape[a]:
                    ok = False
                hit_out[n_hit, a] = v
            if ok:
                hit_beam[n_hit] = b
                n_hit += 1
    return n_miss, n_hit


class LogOddsMap:
    """Sparse log-odds occupancy on a world's voxel grid.

    Parameters
    ----------
    grid : VoxelGrid
        The prior world's grid (the map's voxels are its voxels).
    l_hit, l_miss : float
        Log-odds added for an echo in a voxel (> 0) and for a beam crossing it (< 0).
    l_min, l_max : float
        Clamping bounds (``l_min < 0 < l_max``): how much evidence a voxel keeps.
    l_occ : float
        A voxel becomes occupied when its log-odds reaches ``l_occ`` (``0 < l_occ <= l_max``).
    l_free : float
        An occupied voxel leaves the occupied state when its log-odds falls below
        ``l_free`` (``l_min <= l_free <= l_occ``; the gap is the hysteresis).
    l_clear : float
        A voxel counts as confidently free (``MapDelta.cleared``) when its log-odds falls to
        ``l_clear`` (``l_min <= l_clear < 0``; default two misses and no echo).

    Attributes
    ----------
    nblocks : tuple of 3 int
        Blocks of 16^3 voxels along each axis (block ``(i, j, k)`` holds voxels ``16 i .. 16 i + 15``, ...).
    index : ndarray, int32
        Per block (C order over ``nblocks``): its slot in the pool, -1 if never touched.
    block_ids : ndarray, int64
        Per slot (the first :attr:`allocated_blocks`): its block.
    """

    def __init__(self, grid: VoxelGrid, l_hit: float = 0.85, l_miss: float = -0.4, l_min: float = -2.0,
                 l_max: float = 3.5, l_occ: float = 0.85, l_free: float = 0.0, l_clear: float = -0.8):
        if not (l_hit > 0 and l_miss < 0 and l_min < 0 < l_max and 0 < l_occ <= l_max and l_min <= l_free <= l_occ
                and l_min <= l_clear < 0):
            raise ValueError("log-odds parameters need l_hit > 0 > l_miss, l_min < 0 < l_max, "
                             "0 < l_occ <= l_max, l_min <= l_free <= l_occ and l_min <= l_clear < 0")
        self.l_clear = float(l_clear)
        self.grid = grid
        self.l_hit, self.l_miss, self.l_min, self.l_max = float(l_hit), float(l_miss), float(l_min), float(l_max)
        self.l_occ, self.l_free = float(l_occ), float(l_free)
        self.shape = tuple(int(n) for n in grid.shape)
        self.nblocks = tuple(int(math.ceil(n / LOGODDS_BLOCK)) for n in self.shape)
        self.index = np.full(int(np.prod(self.nblocks)), -1, dtype=np.int32)
        self.logodds = np.zeros((0, _BV), dtype=np.float32)
        self.state = np.zeros((0, _BV), dtype=np.uint8)
        self.block_ids = np.zeros(0, dtype=np.int64)  # per slot: its block id
        self.used = 0
        # per voxel that ever held an echo (sorted keys): the sum of its echo points (metres) and their count
        self._echo_keys = np.zeros(0, dtype=np.int64)
        self._echo_sum = np.zeros((0, 3), dtype=np.float64)
        self._echo_n = np.zeros(0, dtype=np.int64)

    # ------------------------------------------------------------------ storage
    @property
    def allocated_blocks(self) -> int:
        """Blocks allocated so far (each ``16^3`` voxels)."""
        return self.used

    @property
    def nbytes(self) -> int:
        """Bytes held: the coarse index, the allocated part of the pool and the echo sums."""
        return int(self.index.nbytes + self.used * (_BV * 5 + 8) + 40 * len(self._echo_keys))

    def _add_echoes(self, keys: np.ndarray, points: np.ndarray) -> None:
        """Add echo points (metres, rows) to the running sums of their voxels (``keys``)."""
        if len(keys) == 0:
            return
        uk, inv = np.unique(keys, return_inverse=True)
        s = np.zeros((len(uk), 3))
        np.add.at(s, inv, points)
        n = np.bincount(inv, minlength=len(uk)).astype(np.int64)
        pos = np.searchsorted(self._echo_keys, uk)
        old = pos < len(self._echo_keys)
        old[old] = self._echo_keys[pos[old]] == uk[old]
        self._echo_sum[pos[old]] += s[old]
        self._echo_n[pos[old]] += n[old]
        new = ~old
        if new.any():
            self._echo_keys = np.insert(self._echo_keys, pos[new], uk[new])
            self._echo_sum = np.insert(self._echo_sum, pos[new], s[new], axis=0)
            self._echo_n = np.insert(self._echo_n, pos[new], n[new])

    def _split(self, vox: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(block id, index inside the block) of voxel rows."""
        e = LOGODDS_BLOCK
        b = vox // e
        loc = vox - b * e
        _, nby, nbz = self.nblocks
        return (b[:, 0] * nby + b[:, 1]) * nbz + b[:, 2], (loc[:, 0] * e + loc[:, 1]) * e + loc[:, 2]

    def _slots(self, bids: np.ndarray) -> np.ndarray:
        """Slots of the given blocks, allocating the missing ones."""
        s = self.index[bids]
        new = sorted_unique(bids[s < 0])
        if len(new):
            need = self.used + len(new)
            if need > len(self.logodds):
                cap = max(need, 2 * len(self.logodds), 16)
                for name, dt in (("logodds", np.float32), ("state", np.uint8)):
                    grown = np.zeros((cap, _BV), dtype=dt)
                    grown[: self.used] = getattr(self, name)[: self.used]
                    setattr(self, name, grown)
                ids = np.zeros(cap, dtype=np.int64)
                ids[: self.used] = self.block_ids[: self.used]
                self.block_ids = ids
            slots = np.arange(self.used, need, dtype=np.int32)
            self.index[new] = slots
            self.block_ids[slots] = new
            self.used = need
            s = self.index[bids]
        return s.astype(np.int64)

    def _keys(self, vox: np.ndarray) -> np.ndarray:
        ny, nz = self.shape[1], self.shape[2]
        return (vox[:, 0] * ny + vox[:, 1]) * nz + vox[:, 2]

    def _unkey(self, keys: np.ndarray) -> np.ndarray:
        ny, nz = self.shape[1], self.shape[2]
        return np.stack([keys // (ny * nz), (keys // nz) % ny, keys % nz], axis=-1).astype(np.int64)

    # ------------------------------------------------------------------ queries
    def logodds_at(self, vox) -> np.ndarray:
        """The log-odds of voxel rows (K, 3) (0 where never sensed), float32."""
        v = np.atleast_2d(np.asarray(vox, dtype=np.int64))
        bid, loc = self._split(v)
        s = self.index[bid]
        out = np.zeros(len(v), dtype=np.float32)
        ok = s >= 0
        out[ok] = self.logodds[s[ok], loc[ok]]
        return out

    def occupied_voxels(self) -> np.ndarray:
        """The occupied voxels, int64 (K, 3), sorted by (i, j, k)."""
        if self.used == 0:
            return np.zeros((0, 3), dtype=np.int64)
        slot, loc = np.nonzero(self.state[: self.used])
        e = LOGODDS_BLOCK
        _, nby, nbz = self.nblocks
        bid = self.block_ids[slot]
        bc = np.stack([bid // (nby * nbz), (bid // nbz) % nby, bid % nbz], axis=-1)
        lc = np.stack([loc // (e * e), (loc // e) % e, loc % e], axis=-1)
        vox = (bc * e + lc).astype(np.int64)
        return self._unkey(np.sort(self._keys(vox)))

    def echo_means_m(self, vox) -> np.ndarray:
        """The mean echo point (metres, (K, 3)) of each voxel row (K, 3); ``nan`` rows where no echo landed.

        A surface crossing a voxel is sampled by the echoes that land in it, so their mean lies
        near the surface (within the range noise over the square root of their count, plus the
        surface's curvature across the voxel), where the voxel's cube reaches up to a voxel
        diagonal in front of it.
        """
        v = np.asarray(vox, dtype=np.int64).reshape(-1, 3)
        out = np.full((len(v), 3), np.nan)
        if len(v) == 0 or len(self._echo_keys) == 0:
            return out
        k = self._keys(v)
        pos = np.minimum(np.searchsorted(self._echo_keys, k), len(self._echo_keys) - 1)
        ok = self._echo_keys[pos] == k
        out[ok] = self._echo_sum[pos[ok]] / self._echo_n[pos[ok], None]
        return out

    def occupied_points_m(self) -> np.ndarray:
        """Centres (metres, (K, 3)) of :meth:`occupied_voxels`."""
        return self.grid.origin + (self.occupied_voxels() + 0.5) * self.grid.resolution

    # ------------------------------------------------------------------ update
    def integrate(self, ping: Ping) -> MapDelta:
        """Fuse one ping (or altimeter measurement) into the map.

        Parameters
        ----------
        ping : Ping
            Origin, world-frame beam directions, ranges (``inf``: free to ``max_range_m``;
            ``nan``: ignored).

        Returns
        -------
        MapDelta
            The voxels that became occupied or left the occupied state, and their box.
        """
        grid = self.grid
        o = np.ascontiguousarray(ping.origin, dtype=np.float64).reshape(3)
        d = np.ascontiguousarray(ping.directions, dtype=np.float64).reshape(-1, 3)
        r = np.asarray(ping.ranges, dtype=np.float64).reshape(-1)
        half = 0.5 * float(grid.resolution.min())
        has_hit = np.isfinite(r)
        free_len = np.where(has_hit, np.maximum(np.where(has_hit, r, 0.0) - half, 0.0),
                            np.where(np.isnan(r), 0.0, float(ping.max_range_m)))
        # the echo's voxel: nudged along the beam so an echo exactly on a face lands in the voxel behind it
        hit_pt = o + (np.where(has_hit, r, 0.0) + HIT_NUDGE * half)[:, None] * d
        # each axis step moves at most one voxel: a walk records at most sum |d_a| L / res_a + 3 voxels per beam
        cap = int(np.ceil((free_len[:, None] * np.abs(d) / grid.resolution).sum()) + 4 * len(d) + 4)
        miss = np.empty((cap, 3), dtype=np.int64)
        hits = np.empty((len(d), 3), dtype=np.int64)
        hit_beam = np.empty(len(d), dtype=np.int64)
        n_miss, n_hit = _beam_voxels(np.ascontiguousarray(grid.origin), np.ascontiguousarray(grid.resolution),
                                     np.asarray(self.shape, dtype=np.int64), o, d, free_len, hit_pt, has_hit,
                                     miss, hits, hit_beam)
        b = hit_beam[:n_hit]
        self._add_echoes(self._keys(hits[:n_hit]), o + r[b, None] * d[b])
        hit_keys = sorted_unique(self._keys(hits[:n_hit]))
        miss_keys = sorted_unique(self._keys(miss[:n_miss]))
        if len(hit_keys) and len(miss_keys):
            pos = np.minimum(np.searchsorted(hit_keys, miss_keys), len(hit_keys) - 1)
            miss_keys = miss_keys[hit_keys[pos] != miss_keys]
        keys = np.concatenate([hit_keys, miss_keys])
        if len(keys) == 0:
            return self._delta(np.zeros(0, np.int64), np.zeros(0, np.int64))
        delta = np.concatenate([np.full(len(hit_keys), self.l_hit, np.float32),
                                np.full(len(miss_keys), self.l_miss, np.float32)])
        vox = self._unkey(keys)
        bid, loc = self._split(vox)
        slot = self._slots(bid)
        old = self.logodds[slot, loc]
        new = np.clip(old + delta, np.float32(self.l_min), np.float32(self.l_max))
        self.logodds[slot, loc] = new
        lc = np.float32(self.l_clear + THRESHOLD_EPS)
        cleared = np.sort(keys[(old > lc) & (new <= lc)])
        was = self.state[slot, loc] != 0
        became = ~was & (new >= np.float32(self.l_occ - THRESHOLD_EPS))
        left = was & (new < np.float32(self.l_free))
        self.state[slot[became], loc[became]] = 1
        self.state[slot[left], loc[left]] = 0
        return self._delta(np.sort(keys[became]), np.sort(keys[left]), cleared)

    def _delta(self, occ_keys: np.ndarray, free_keys: np.ndarray, cleared_keys: np.ndarray | None = None) -> MapDelta:
        occ = self._unkey(occ_keys)
        freed = self._unkey(free_keys)
        cleared = self._unkey(cleared_keys) if cleared_keys is not None else np.zeros((0, 3), dtype=np.int64)
        both = np.concatenate([occ, freed])
        if len(both) == 0:
            return MapDelta(occ, freed, np.full(3, np.inf), np.full(3, -np.inf), cleared)
        g = self.grid
        return MapDelta(occ, freed, g.origin + both.min(axis=0) * g.resolution,
                        g.origin + (both.max(axis=0) + 1) * g.resolution, cleared)
