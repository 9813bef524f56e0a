"""Python face of the compiled search: a grid, its reusable buffers, one query call.

Planners see the world through this object (the OMPL idea of a state space plus
validity checker): voxels, legal moves and free segments, nothing else.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..currents.sampling import NO_CURRENT
from ..world import validity as V
from ..world.grid import VoxelGrid
from ..world.store import blocks_of_dense
from . import kernel as K
from .interrupt import deferred_signals

#: Expansions per compiled call; between calls Python handles pending signals (Ctrl-C).
#: About 10-30 ms of search: the call overhead is invisible, the interrupt latency short.
CHUNK_EXPANSIONS = 1 << 16


class FieldSource(Protocol):
    """A node-cost field in the world's blocks that fills itself on demand (``fields.SafetyField``)."""

    def view(self) -> V.FieldView: ...

    def fill_blocks(self, block_ids) -> None: ...


@dataclass
class CostModel:
    """How an edge adds to G and how H is formed (see :mod:`ftastar.search.kernel`).

    Parameters
    ----------
    mode : int
        ``COST_DISTANCE``, ``COST_RISK`` or ``COST_PAPER``.
    node_cost : FieldSource, ndarray or None
        Per-voxel field E (dimensionless) in the world's blocks (a
        :class:`~ftastar.fields.SafetyField`), or a padded float32 array (a dense
        field, converted to the world's blocks); required unless ``mode == COST_DISTANCE``.
    params : ndarray
        Mode parameters (``COST_RISK``: ``[lam]``; ``COST_PAPER``: 12 values, see
        :func:`ftastar.fields.weights.paper_cost_params`).
    heuristic : int
        ``HEUR_OCTILE`` (exact free-space distance), ``HEUR_EUCLIDEAN`` or
        ``HEUR_ZERO`` (Dijkstra).  Ignored by ``COST_PAPER``, whose H is eq. 23.
    heuristic_weight : float
        Weighted-A* factor epsilon >= 1 (1 = optimal for admissible H).
    current : BlockCurrent, optional
        The water current sampled in the world's blocks
        (:class:`~ftastar.currents.sampling.BlockCurrent`); required by ``COST_TRAVEL``,
        whose ``params`` are ``[lam, h_per_m, n, V_1..V_n, P_1..P_n]`` (see
        :func:`ftastar.search.travel.travel_params`).  With ``lam > 0`` it needs ``node_cost`` too.
    """

    mode: int = K.COST_DISTANCE
    node_cost: Any = None
    params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    heuristic: int = K.HEUR_OCTILE
    heuristic_weight: float = 1.0
    current: Any = None


@dataclass
class SearchOutcome:
    """Result of one grid query (voxel level; planners turn it into a PlanResult).

    ``status`` is ``"found"``, ``"no_path"`` or ``"limit"``; ``limit_reason`` says which
    limit (``"expansions"`` or ``"memory"``) stopped a ``"limit"`` search.
    """

    status: str
    cost: float
    expanded: int
    voxels: np.ndarray  # (n, 3) int64 voxel indices start..goal (empty if not found)
    search_time_s: float
    limit_reason: str = ""
    blocks_touched: int = 0
    state_bytes: int = 0
    field_fill_s: float = 0.0
    current_fill_s: float = 0.0
    #: COST_TRAVEL searches that found no path: the reached voxel nearest the goal (metres), else None
    frontier_m: np.ndarray | None = None


class _DenseField:
    """A padded float32 array as a :class:`FieldSource` of a world's blocks (every block filled)."""

    def __init__(self, occ: V.Occupancy, grid: VoxelGrid, padded: np.ndarray):
        if padded.shape != grid.padded_shape:
            raise ValueError("this cost model needs a padded float32 node_cost field of the grid's padded shape")
        self._view = blocks_of_dense(occ, grid, np.asarray(padded, dtype=np.float32))

    def view(self) -> V.FieldView:
        return self._view

    def fill_blocks(self, block_ids) -> None:  # pragma: no cover - every block is filled
        raise AssertionError("a dense field has every block")


#: Bytes of search state per voxel of a search slot (g float64, stamp uint32, parent uint8).
STATE_BYTES_PER_VOXEL = 13
#: Extra bytes per voxel of a search slot once a travel-time search ran (arrival time, float64).
TIME_BYTES_PER_VOXEL = 8


class GridSearchSpace:
    """Reusable A* over a world's block-stored occupancy.

    Search state (g, stamp, parent) lives in per-block slots, allocated the first
    time a search reaches a block and kept for the next query (whose generation
    stamp makes them unvisited at no cost); memory follows the blocks searches touch.

    Parameters
    ----------
    grid : VoxelGrid
    occupancy : Occupancy or ndarray
        The world's :class:`~ftastar.world.validity.Occupancy` (sparse or dense layout),
        or a padded uint8 array (1 = blocked, the padding layer blocked) taken as the
        dense layout.
    connectivity : {26, 18, 6}
    max_state_bytes : int, optional
        Budget for the search state plus the blocks of the query's field; a query that
        would pass it stops with status ``"limit"`` and ``limit_reason == "memory"``
        (default: no budget).
    """

    def __init__(self, grid: VoxelGrid, occupancy: V.Occupancy | np.ndarray, connectivity: int = 26,
                 max_state_bytes: int | None = None):
        if isinstance(occupancy, np.ndarray):
            occupancy = V.make_occupancy(grid, occupancy)
        self.grid = grid
        self.occupancy = occupancy
        self.connectivity = connectivity
        self.max_state_bytes = max_state_bytes
        # in-block offsets of each move and of the 27-neighbourhood (the block is the padded grid when dense)
        self.loffm, self.deltas, self.lengths, self.boxmask, self.loff27 = K.move_tables(
            occupancy.block, grid.resolution, connectivity)
        self.block_voxels = int(np.prod(occupancy.block))
        n_blocks = int(np.prod(occupancy.nblocks))
        self._sslot = np.full(n_blocks, -1, dtype=np.int32)
        self._alloc = np.zeros(2, dtype=np.int64)
        self._g = np.empty(0, dtype=np.float64)
        self._stamp = np.empty(0, dtype=np.uint32)
        self._parent = np.empty(0, dtype=np.uint8)
        self._tnode = np.empty(1, dtype=np.float64)  # per-slot arrival times, kept once a COST_TRAVEL query ran
        self._timed = False
        self._gen = 0
        self._heap = np.empty(1 << 17)  # the kernel's heap: key and node side by side
        self._octile = K.octile_constants(grid.resolution)
        self._no_field = V.ZERO_FIELD

    # ------------------------------------------------------------- state slots
    @property
    def state_bytes(self) -> int:
        """Bytes of search state allocated (slots x block voxels x 13, or 21 with arrival times)."""
        return int(self._alloc[K.A_CAP]) * self.block_voxels * self._bytes_per_voxel + self._sslot.nbytes

    @property
    def _bytes_per_voxel(self) -> int:
        return STATE_BYTES_PER_VOXEL + (TIME_BYTES_PER_VOXEL if self._timed else 0)

    def _start_timing(self) -> None:
        """Keep arrival times from now on (a COST_TRAVEL query)."""
        if not self._timed:
            self._timed = True
            self._tnode = np.zeros(max(len(self._g), 1), dtype=np.float64)

    def _grow(self, other_bytes: int = 0) -> bool:
        """Double the slot capacity within the budget (less ``other_bytes``); False if it is spent."""
        cap = int(self._alloc[K.A_CAP])
        n_blocks = len(self._sslot)
        new = min(max(2 * cap, 1 if self.block_voxels > 4096 else 64), n_blocks)
        if self.max_state_bytes is not None:
            afford = ((self.max_state_bytes - other_bytes - self._sslot.nbytes)
                      // (self.block_voxels * self._bytes_per_voxel))
            new = min(new, int(afford))
        if new <= cap:
            return False
        nv = new * self.block_voxels
        used = int(self._alloc[K.A_USED]) * self.block_voxels
        arrays = [("_g", np.float64), ("_stamp", np.uint32), ("_parent", np.uint8)]
        if self._timed:
            arrays.append(("_tnode", np.float64))
        for name, dt in arrays:
            old = getattr(self, name)
            arr = np.empty(nv, dtype=dt)
            arr[:used] = old[:used]
            setattr(self, name, arr)
        self._alloc[K.A_CAP] = new
        return True

    def _next_generation(self) -> None:
        self._gen += 1
        if 2 * self._gen + 1 >= 2**32:
            self._stamp[:] = 0
            self._gen = 1

    def reset(self) -> None:
        """Release every search slot (the next query starts with none)."""
        self._sslot[:] = -1
        self._alloc[:] = 0
        self._g = np.empty(0, dtype=np.float64)
        self._stamp = np.empty(0, dtype=np.uint32)
        self._parent = np.empty(0, dtype=np.uint8)
        self._tnode = np.empty(1, dtype=np.float64)
        self._timed = False

    # ------------------------------------------------------------- queries
    def node_id(self, ijk) -> int:
        """The kernel's node id of voxel ``ijk``."""
        t = np.asarray(ijk, dtype=np.int64).reshape(3) + 1
        e = np.asarray(self.occupancy.block, dtype=np.int64)
        nb = self.occupancy.nblocks
        b = int(np.ravel_multi_index(tuple(t // e), nb))
        loc = int(np.ravel_multi_index(tuple(t % e), tuple(int(v) for v in e)))
        return b * self.block_voxels + loc

    def search(
        self,
        start_ijk,
        goal_ijk,
        cost: CostModel | None = None,
        max_expansions: int | None = None,
        goal_set: Any = None,
    ) -> SearchOutcome:
        """One A* query from a free voxel to a free voxel or to a set of voxels.

        Parameters
        ----------
        start_ijk, goal_ijk : array_like (3,)
            Voxel indices.  With ``goal_set``, ``goal_ijk`` only names the point a travel
            search's "no path" measures its frontier against (None: the set's first voxel).
        cost : CostModel, optional
        max_expansions : int, optional
        goal_set : GoalVoxels, optional
            A goal region's voxels (:func:`ftastar.world.goal_region.goal_voxels`: ``lo`` (3,)
            voxel index of ``mask[0, 0, 0]``, ``mask`` a bool box): the search ends on the first
            goal voxel it pops -- the cheapest one for an admissible, consistent heuristic --
            and ``voxels[-1]`` is that voxel.  None: the one-voxel set ``{goal_ijk}``.
        """
        cost = cost or CostModel()
        occ = self.occupancy
        s = self.node_id(start_ijk)
        goal_box, goal_mask = self._goal_arrays(goal_ijk, goal_set)
        if goal_ijk is None:
            goal_ijk = np.argwhere(np.asarray(goal_set.mask))[0] + np.asarray(goal_set.lo, dtype=np.int64)
        self._next_generation()
        params = np.asarray(cost.params, dtype=np.float64)
        travel = cost.mode == K.COST_TRAVEL
        use_field = cost.mode in (K.COST_RISK, K.COST_PAPER) or (travel and params[K.P_LAMBDA] > 0)
        source: Any = None
        if use_field:
            if cost.node_cost is None:
                raise ValueError("this cost model needs a node_cost field")
            source = cost.node_cost
            if isinstance(source, np.ndarray):
                source = _DenseField(occ, self.grid, source)
            fld = source.view()
        else:
            fld = self._no_field
        current: Any = None
        cur = NO_CURRENT
        if travel:
            if cost.current is None:
                raise ValueError("COST_TRAVEL needs a current (a BlockCurrent)")
            current = cost.current
            cur = current.view()
            self._start_timing()
        limit = np.int64(max_expansions if max_expansions else np.iinfo(np.int64).max)
        state = np.zeros(K.N_STATE, dtype=np.int64)
        t0 = time.perf_counter()
        fill_s = cur_fill_s = 0.0
        reason = ""
        st_xyz = np.asarray(start_ijk, dtype=np.int64).reshape(3) + 1
        ready = False  # the start's neighbourhood must be ready before the first kernel call
        goal_cost = np.inf

        def other_bytes() -> int:
            return (int(getattr(source, "bytes", 0)) if source is not None else 0) + \
                (int(current.bytes) if current is not None else 0)

        while True:
            if not ready:
                status = K.neighbourhood_ready(occ, fld, use_field, cur, travel, self._sslot, self._alloc,
                                               self._stamp, *st_xyz)
                if status == 0:
                    ready = True
                    continue
            else:
                # one chunk of expansions with signals held back; a pending Ctrl-C is delivered between chunks
                # (KeyboardInterrupt), and the query's state (this generation's slots, heap, counters) is
                # simply abandoned: the next query takes a new generation
                with deferred_signals():
                    status, goal_cost, heap = K.astar_kernel(
                        occ, fld, cur, s, goal_box, goal_mask, self.deltas, self.lengths, self.boxmask, self.loff27, self.loffm,
                        self._octile, int(cost.mode), params, int(cost.heuristic), float(cost.heuristic_weight),
                        self._sslot, self._alloc, self._g, self._stamp, self._parent, self._tnode, self._gen,
                        self._heap, state, limit, CHUNK_EXPANSIONS,
                    )
                self._heap = heap
                if status == K.ST_MORE:
                    continue
                if status in (K.ST_FOUND, K.ST_NO_PATH, K.ST_LIMIT):
                    reason = "expansions" if status == K.ST_LIMIT else ""
                    break
            if status == K.ST_NEED_SLOTS:
                if not self._grow(other_bytes()):
                    status, reason = K.ST_LIMIT, "memory"
                    break
            elif status == K.ST_NEED_FIELD:
                if self.max_state_bytes is not None and other_bytes() + self.state_bytes > self.max_state_bytes:
                    status, reason = K.ST_LIMIT, "memory"
                    break
                tf = time.perf_counter()
                source.fill_blocks(V.needed_blocks(fld))
                fill_s += time.perf_counter() - tf
                fld = source.view()
            elif status == K.ST_NEED_CURRENT:
                blocks = V.needed_blocks(cur)
                if self.max_state_bytes is not None and (other_bytes() + self.state_bytes
                                                         + len(blocks) * current.block_bytes() > self.max_state_bytes):
                    status, reason = K.ST_LIMIT, "memory"
                    break
                tf = time.perf_counter()
                current.fill_blocks(blocks)
                cur_fill_s += time.perf_counter() - tf
                cur = current.view()
        expanded = int(state[K.S_EXPANDED])
        frontier = None
        if status == K.ST_FOUND:
            gl = int(state[K.S_GOAL])
            tiled = K.reconstruct(occ, self._sslot, self._parent, self.deltas, s, gl, int(expanded) + 1)
            voxels = tiled - 1
        else:
            voxels = np.empty((0, 3), dtype=np.int64)
            if travel and status == K.ST_NO_PATH:
                frontier = self.nearest_reached(goal_ijk)
        dt = time.perf_counter() - t0
        name = {K.ST_FOUND: "found", K.ST_NO_PATH: "no_path", K.ST_LIMIT: "limit"}[int(status)]
        return SearchOutcome(name, float(goal_cost) if status == K.ST_FOUND else float("inf"), int(expanded),
                             voxels, dt, reason, int(self._alloc[K.A_USED]), self.state_bytes + other_bytes(), fill_s,
                             cur_fill_s, frontier)

    @staticmethod
    def _goal_arrays(goal_ijk, goal_set) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's goal box (tiled, inclusive) and flat uint8 mask of a point goal or a goal set."""
        if goal_set is None:
            t = np.asarray(goal_ijk, dtype=np.int64).reshape(3) + 1
            return np.concatenate([t, t]), np.ones(1, dtype=np.uint8)
        mask = np.asarray(goal_set.mask, dtype=bool)
        if mask.ndim != 3 or not mask.any():
            raise ValueError("a goal set needs a 3-D mask with at least one goal voxel")
        t = np.asarray(goal_set.lo, dtype=np.int64).reshape(3) + 1
        return (np.concatenate([t, t + np.asarray(mask.shape, dtype=np.int64) - 1]),
                np.ascontiguousarray(mask.astype(np.uint8).ravel()))

    def nearest_reached(self, goal_ijk) -> np.ndarray | None:
        """Centre (metres) of the voxel the last query closed nearest to ``goal_ijk``, or None."""
        closed = np.uint32(2 * self._gen + 1)
        bv = self.block_voxels
        best, best_d = None, np.inf
        goal_t = np.asarray(goal_ijk, dtype=np.int64).reshape(3) + 1
        e = np.asarray(self.occupancy.block, dtype=np.int64)
        for b in np.flatnonzero(self._sslot >= 0):
            sl = int(self._sslot[b])
            loc = np.flatnonzero(self._stamp[sl * bv:(sl + 1) * bv] == closed)
            if len(loc) == 0:
                continue
            bxyz = np.array(np.unravel_index(int(b), self.occupancy.nblocks))
            t = bxyz * e + np.stack(np.unravel_index(loc, tuple(int(v) for v in e)), axis=1)
            d = ((t - goal_t) ** 2).sum(1)
            i = int(np.argmin(d))
            if d[i] < best_d:
                best_d, best = d[i], t[i] - 1
        return None if best is None else self.grid.voxel_to_world(best[None])[0]

    # ------------------------------------------------------------- validity
    def segment_free(self, p_m, q_m) -> bool:
        """True if the straight segment p->q (metres) touches only free voxels."""
        return bool(V.segment_free(self.occupancy, np.asarray(p_m, float), np.asarray(q_m, float)))

    def segments_free(self, P, Q) -> np.ndarray:
        """:meth:`segment_free` for each row pair of P and Q (metres)."""
        return V.segments_free(self.occupancy, np.ascontiguousarray(P, float), np.ascontiguousarray(Q, float))

    def points_free(self, P) -> np.ndarray:
        """True where each point's voxel (rows of P, metres) is free."""
        return V.points_free(self.occupancy, np.ascontiguousarray(np.atleast_2d(P), float))


def space_for(world, connectivity: int = 26) -> GridSearchSpace:
    """The (cached) :class:`GridSearchSpace` over a world's inflated occupancy.

    Cached on the world per connectivity (``world.caches.search_spaces``;
    ``world.caches.clear()`` releases the search state).  The search-state budget is
    ``world.caches.max_state_bytes`` (set by ``--max-memory``).
    """
    cache = world.caches.search_spaces
    sp = cache.get(connectivity)
    if sp is None or sp.occupancy is not world.occupancy:
        sp = GridSearchSpace(world.grid, world.occupancy, connectivity)
        cache[connectivity] = sp
    sp.max_state_bytes = world.caches.max_state_bytes
    return sp
