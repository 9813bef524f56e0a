"""D* Lite on the grid kernel: an incremental backward search whose start (the vehicle) moves.

:class:`DStarLite` keeps one search's state between queries: ``compute(start)`` plans (the
first call is the initial plan; later ones repair), ``update(change, start)`` tells it what
a map update (:func:`ftastar.world.update.apply_map_change`) changed.  The compiled loop is
:mod:`.dstar_kernel`; the graph, the move rule and the edge costs are the A* kernel's
(:mod:`.kernel`), so on the same world D* Lite's cost equals an optimal A* search's.

Field blocks: a search asks for the field of each neighbourhood it expands (like the A*
kernel: the loop returns, the driver fills, it resumes).  An update fills, before
re-evaluating, the field of the changed box in every block this search holds state for
(their values were reset by the update; the re-evaluation reads them).
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from ..currents.sampling import NO_CURRENT
from ..world import validity as V
from . import dstar_kernel as D
from . import kernel as K
from .interrupt import deferred_signals
from .space import CostModel

#: Expansions per compiled call (signals are delivered between calls).
CHUNK_EXPANSIONS = 1 << 16

#: Expansions per compiled call when a deadline is given (a few milliseconds).
DEADLINE_CHUNK = 1 << 12

#: Bytes of D* Lite state per voxel of a slot (g, rhs float64; version uint32).
STATE_BYTES_PER_VOXEL = 20

#: Cost models D* Lite runs (``COST_TRAVEL`` has time-dependent edges: not supported).
SUPPORTED_COSTS = (K.COST_DISTANCE, K.COST_RISK, K.COST_PAPER)


def _ints(t) -> tuple[int, int, int]:
    """Three tiled coordinates as Python ints (the compiled functions take them as scalars)."""
    return int(t[0]), int(t[1]), int(t[2])


class DStarResult(NamedTuple):
    """One :meth:`DStarLite.compute`.

    Attributes
    ----------
    cost : float
        The path's cost under the cost model (inf: no path, or a limit stopped the search).
    path_vox : ndarray, int64 (K, 3)
        Voxel indices from the start to the goal (empty without a path).
    expansions : int
        Queue pops of this call (the initial plan's, or the repair's).
    time_s : float
        Wall time of the call, seconds (field fills included).
    status : str
        ``"found"``, ``"no_path"`` or ``"limit"`` (``limit_reason`` says which).
    limit_reason : str
        ``"expansions"`` or ``"memory"`` for a ``"limit"``.
    field_fill_s : float
        Seconds spent filling field blocks.
    """

    cost: float
    path_vox: np.ndarray
    expansions: int
    time_s: float
    status: str = "found"
    limit_reason: str = ""
    field_fill_s: float = 0.0


class DStarLite:
    """D* Lite (Koenig & Likhachev 2002, optimised version) over a world's block store.

    Parameters
    ----------
    world : World
        The map; ``world.occupancy`` is re-read at every call (a map update replaces it).
    cost_model : CostModel
        ``COST_DISTANCE``, ``COST_RISK`` (``node_cost`` a field source such as
        :class:`~ftastar.fields.SafetyField`, ``params = [lam]``) or ``COST_PAPER`` (the
        12-value vector of :func:`ftastar.fields.weights.paper_cost_params`; only ``w_pot``
        and ``w_dist`` are used: the edge cost of eq. 20, heuristic ``w_dist`` x octile
        distance, consistent -- eq. 23's is not).  ``heuristic`` and ``heuristic_weight``
        are not used (D* Lite needs a consistent heuristic).
    goal_vox : array_like, int (3,)
        The goal voxel (fixed for the object's life).
    goal_set : GoalVoxels, optional
        A goal region's voxels (:func:`ftastar.world.goal_region.goal_voxels`): the search ends
        on any of them (each keeps rhs = 0, a multi-source backward search); ``goal_vox`` is then
        not used.  Fixed for the object's life: goal voxels a map update blocks are no longer
        reachable (a blocked voxel has no edges), voxels it frees are not added.
    connectivity : {26, 18, 6}
    max_state_bytes : int, optional
        Budget of the search state; default ``world.caches.max_state_bytes``.
    """

    def __init__(self, world, cost_model: CostModel, goal_vox, connectivity: int = 26,
                 max_state_bytes: int | None = None, goal_set: Any = None):
        if cost_model.mode not in SUPPORTED_COSTS:
            raise ValueError(f"D* Lite runs COST_DISTANCE, COST_RISK and COST_PAPER; got cost mode {cost_model.mode}")
        self.world = world
        self.cost = cost_model
        self.params = np.asarray(cost_model.params, dtype=np.float64)
        self.use_field = cost_model.mode in (K.COST_RISK, K.COST_PAPER)
        if self.use_field and cost_model.node_cost is None:
            raise ValueError("this cost model needs a node_cost field (a SafetyField)")
        self.source: Any = cost_model.node_cost if self.use_field else None
        self.hw = float(self.params[K.P_W_DIST]) if cost_model.mode == K.COST_PAPER else 1.0
        self._oc = K.octile_constants(world.grid.resolution)  # the heuristic's step lengths (m)
        occ = world.occupancy
        _, self.deltas, self.lengths, self.boxmask, _ = K.move_tables(occ.block, world.grid.resolution, connectivity)
        self.bv = int(np.prod(occ.block))
        self.goal = np.asarray(goal_vox, dtype=np.int64).reshape(3)
        self.goal_set = goal_set
        if goal_set is None:
            t = self.goal + 1
            self._gbox, self._gmask = np.concatenate([t, t]), np.ones(1, dtype=np.uint8)
        else:
            mask = np.asarray(goal_set.mask, dtype=bool)
            if mask.ndim != 3 or not mask.any():
                raise ValueError("a goal set needs a 3-D mask with at least one goal voxel")
            lo = np.asarray(goal_set.lo, dtype=np.int64).reshape(3) + 1
            self._gbox = np.concatenate([lo, lo + np.asarray(mask.shape, dtype=np.int64) - 1])
            self._gmask = np.ascontiguousarray(mask.astype(np.uint8).ravel())
        self.max_state_bytes = max_state_bytes if max_state_bytes is not None else world.caches.max_state_bytes
        self._sslot = np.full(int(np.prod(occ.nblocks)), -1, dtype=np.int32)
        self._alloc = np.zeros(2, dtype=np.int64)
        self._g = np.empty(0)
        self._rhs = np.empty(0)
        self._ver = np.empty(0, dtype=np.uint32)
        self._heap = (np.empty(1024), np.empty(1024), np.empty(1024, dtype=np.int64), np.empty(1024, dtype=np.uint32))
        self._cnt = np.zeros(D.N_COUNTERS, dtype=np.int64)
        self.km = 0.0
        self._last: np.ndarray | None = None
        self._started = False

    # ------------------------------------------------------------------ state
    @property
    def state_bytes(self) -> int:
        """Bytes of search state allocated."""
        return int(self._alloc[K.A_CAP]) * self.bv * STATE_BYTES_PER_VOXEL + self._sslot.nbytes

    @property
    def blocks_touched(self) -> int:
        """Blocks this search holds state for."""
        return int(self._alloc[K.A_USED])

    def _grow(self) -> bool:
        cap = int(self._alloc[K.A_CAP])
        new = min(max(2 * cap, 1 if self.bv > 4096 else 64), len(self._sslot))
        if self.max_state_bytes is not None:
            other = int(getattr(self.source, "bytes", 0)) if self.source is not None else 0
            new = min(new, int((self.max_state_bytes - other - self._sslot.nbytes) // (self.bv * STATE_BYTES_PER_VOXEL)))
        if new <= cap:
            return False
        nv = new * self.bv
        used = cap * self.bv
        for name, dt, fill in (("_g", np.float64, np.inf), ("_rhs", np.float64, np.inf), ("_ver", np.uint32, 0)):
            arr = np.full(nv, fill, dtype=dt)
            arr[:used] = getattr(self, name)[:used]
            setattr(self, name, arr)
        self._alloc[K.A_CAP] = new
        return True

    def _view(self):
        return self.source.view() if self.use_field else V.ZERO_FIELD

    def _fill(self, fld) -> float:
        t = time.perf_counter()
        self.source.fill_blocks(V.needed_blocks(fld))
        return time.perf_counter() - t

    def _check_reads(self, fld) -> None:
        if self.use_field and fld.need[0] != 0:  # pragma: no cover - a broken invariant, never a user error
            blocks = V.needed_blocks(fld)
            raise RuntimeError(f"D* Lite read unfilled field blocks {blocks[:4].tolist()}")

    def _goal_tiled(self) -> np.ndarray:
        """Tiled coordinates (K, 3) of the goal voxels."""
        if self.goal_set is None:
            return (self.goal + 1)[None, :]
        lo = self._gbox[:3]
        shape = tuple(int(v) for v in self._gbox[3:] - lo + 1)
        return np.argwhere(self._gmask.reshape(shape) != 0) + lo

    def _init(self, start_t) -> str:
        # every goal voxel is a source (rhs = 0): seeded in one compiled loop, which stops for the
        # slots and field blocks a goal voxel's neighbourhood needs (a region has thousands of voxels)
        goals = np.ascontiguousarray(self._goal_tiled(), dtype=np.int64)
        start = np.ascontiguousarray(start_t, dtype=np.int64)
        k = 0
        while True:
            fld = self._view()
            st, k, *heap = D.seed_goals(self.world.occupancy, fld, self.use_field, NO_CURRENT, self._sslot,
                                        self._alloc, self._ver, self._rhs, goals, k, start, self._oc, self.hw,
                                        *self._heap, self._cnt)
            self._heap = tuple(heap)
            if st == 0:
                break
            if st == K.ST_NEED_SLOTS and not self._grow():
                return "memory"
            if st == K.ST_NEED_FIELD:
                self._fill(fld)
        self._started = True
        self._last = start_t.copy()
        return ""

    # ------------------------------------------------------------------ queries
    def compute(self, start_vox, max_expansions: int | None = None, deadline_s: float | None = None) -> DStarResult:
        """Plan (first call) or repair (later calls) from ``start_vox`` to the goal.

        "No path" is a normal result (``cost == inf``, status ``"no_path"``).  The start
        moving since the last call adds the heuristic distance it moved to ``km``.
        ``deadline_s`` (a ``time.perf_counter()`` value) stops the search between chunks of
        expansions with status ``"limit"`` (reason ``"time"``); the state stays valid and the
        next call continues.
        """
        t0 = time.perf_counter()
        start_t = np.asarray(start_vox, dtype=np.int64).reshape(3) + 1
        fill_s = 0.0
        if not self._started:
            why = self._init(start_t)
            if why:
                return DStarResult(np.inf, np.empty((0, 3), np.int64), 0, time.perf_counter() - t0, "limit", why)
        else:
            self._move_start(start_t)
        e0 = int(self._cnt[D.C_EXPANDED])
        limit = np.int64(e0 + max_expansions if max_expansions else np.iinfo(np.int64).max)
        occ = self.world.occupancy
        reason = ""
        chunk = CHUNK_EXPANSIONS if deadline_s is None else DEADLINE_CHUNK
        while True:
            if deadline_s is not None and time.perf_counter() > deadline_s:
                reason = "time"
                break
            fld = self._view()
            with deferred_signals():
                st, *heap = D.dstar_compute(occ, fld, self.use_field, *_ints(start_t), self._gbox, self._gmask, self.deltas,
                                            self.lengths,
                                            self.boxmask, int(self.cost.mode), self.params, self._oc, self.hw, self.km,
                                            self._sslot, self._alloc, self._g, self._rhs, self._ver, *self._heap,
                                            self._cnt, limit, chunk)
            self._heap = tuple(heap)
            if st == K.ST_MORE:
                continue
            if st == K.ST_NEED_SLOTS:
                if not self._grow():
                    reason = "memory"
                    break
                continue
            if st == K.ST_NEED_FIELD:
                if self.max_state_bytes is not None and (self.state_bytes + int(getattr(self.source, "bytes", 0))
                                                         > self.max_state_bytes):
                    reason = "memory"
                    break
                fill_s += self._fill(fld)
                continue
            if st == K.ST_LIMIT:
                reason = "expansions"
            break
        expanded = int(self._cnt[D.C_EXPANDED]) - e0
        if reason:
            return DStarResult(np.inf, np.empty((0, 3), np.int64), expanded, time.perf_counter() - t0, "limit", reason,
                               fill_s)
        fld = self._view()
        tiled, cost = D.dstar_path(occ, fld, self.use_field, *_ints(start_t), self._gbox, self._gmask, self.deltas,
                                   self.lengths, self.boxmask,
                                   int(self.cost.mode), self.params, self._sslot, self._g, self._rhs,
                                   int(4 * np.sum(self.world.grid.shape)) + 16)
        self._check_reads(fld)
        status = "found" if np.isfinite(cost) else "no_path"
        return DStarResult(float(cost), tiled - 1, expanded, time.perf_counter() - t0, status, "", fill_s)

    def _move_start(self, start_t: np.ndarray) -> None:
        if self._last is not None and np.any(start_t != self._last):
            # the heuristic's distance the start moved (the octile metric, as the kernel's heuristic)
            d = np.abs(np.asarray(start_t, dtype=np.int64) - self._last)
            self.km += float(D.heuristic(self._oc, self.hw, int(d[0]), int(d[1]), int(d[2]), 0, 0, 0))
        self._last = start_t.copy()

    def update(self, change, start_vox) -> int:
        """Take a map update into account (call :meth:`compute` next); the vertices re-evaluated.

        Every vertex this search holds state for in the change's boxes (the occupancy box
        and, for a field cost, the field box), grown by one voxel so the predecessors of
        every changed edge are included, gets its rhs recomputed and is queued if
        inconsistent.  ``km`` grows by the heuristic distance the start moved.
        """
        start_t = np.asarray(start_vox, dtype=np.int64).reshape(3) + 1
        if not self._started:
            return 0
        if self.use_field and self.world.caches.safety_field is not self.source:
            raise ValueError("the world's cached safety field is no longer this search's: the map update reset "
                             "another field, so this search's field values are stale")
        self._move_start(start_t)
        lo = np.asarray(change.field_lo_vox if self.use_field else change.occ_lo_vox, dtype=np.int64)
        hi = np.asarray(change.field_hi_vox if self.use_field else change.occ_hi_vox, dtype=np.int64)
        if self.use_field:
            lo = np.minimum(lo, change.occ_lo_vox)
            hi = np.maximum(hi, change.occ_hi_vox)
        occ = self.world.occupancy
        shape = np.asarray(occ.shape, dtype=np.int64)
        lo_t = np.clip(lo - 1, 0, shape) + 1  # tiled, one voxel around the box
        hi_t = np.clip(hi + 1, 0, shape) + 1
        if np.any(hi_t <= lo_t):
            return 0
        if self.use_field:
            # the field of the box was reset: fill it in the blocks this search holds state for
            e = np.asarray(occ.block, dtype=np.int64)
            b_lo, b_hi = lo_t // e, (hi_t - 1) // e + 1
            sub = self._sslot.reshape(occ.nblocks)[b_lo[0]:b_hi[0], b_lo[1]:b_hi[1], b_lo[2]:b_hi[2]]
            idx = np.argwhere(sub >= 0) + b_lo
            if len(idx):
                bids = np.ravel_multi_index(tuple(idx.T), occ.nblocks)
                self.source.fill_blocks(bids)
        fld = self._view()
        *heap, n = D.dstar_update_box(occ, fld, self.use_field, *_ints(start_t), self._gbox, self._gmask, lo_t, hi_t, self.deltas,
                                      self.lengths, self.boxmask, int(self.cost.mode), self.params, self._oc, self.hw, self.km,
                                      self._sslot,
                                      self._g, self._rhs, self._ver, *self._heap, self._cnt)
        self._heap = tuple(heap)
        self._check_reads(fld)
        return int(n)
