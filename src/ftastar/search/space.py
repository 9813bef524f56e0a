"""Python face of the compiled search: a grid, its reusable buffers, one query call.

Planners see the world through this object (the OMPL idea of a state space plus
validity checker): voxels, legal moves and free segments, nothing else.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..world import validity as V
from ..world.grid import VoxelGrid
from . import kernel as K
from .interrupt import deferred_signals

#: Expansions per compiled call; between calls Python handles pending signals (Ctrl-C).
#: About 10-30 ms of search: the call overhead is invisible, the interrupt latency short.
CHUNK_EXPANSIONS = 1 << 16


@dataclass
class CostModel:
    """How an edge adds to G and how H is formed (see :mod:`ftastar.search.kernel`).

    Parameters
    ----------
    mode : int
        ``COST_DISTANCE``, ``COST_RISK`` or ``COST_PAPER``.
    node_cost : ndarray or None
        Padded float32 per-voxel field E (dimensionless); required unless
        ``mode == COST_DISTANCE``.
    params : ndarray
        Mode parameters (``COST_RISK``: ``[lam]``; ``COST_PAPER``: 12 values, see
        :func:`ftastar.fields.weights.paper_cost_params`).
    heuristic : int
        ``HEUR_OCTILE`` (exact free-space distance), ``HEUR_EUCLIDEAN`` or
        ``HEUR_ZERO`` (Dijkstra).  Ignored by ``COST_PAPER``, whose H is eq. 23.
    heuristic_weight : float
        Weighted-A* factor epsilon >= 1 (1 = optimal for admissible H).
    """

    mode: int = K.COST_DISTANCE
    node_cost: np.ndarray | None = None
    params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    heuristic: int = K.HEUR_OCTILE
    heuristic_weight: float = 1.0


@dataclass
class SearchOutcome:
    """Result of one grid query (voxel level; planners turn it into a PlanResult)."""

    status: str  # "found" | "no_path" | "limit"
    cost: float
    expanded: int
    voxels: np.ndarray  # (n, 3) int64 voxel indices start..goal (empty if not found)
    search_time_s: float


class GridSearchSpace:
    """Reusable A* over a padded occupancy grid.

    Parameters
    ----------
    grid : VoxelGrid
    blocked_padded : ndarray, uint8, shape ``grid.padded_shape``
        1 = blocked; the padding layer must be blocked.
    connectivity : {26, 18, 6}
    occupancy : Occupancy, optional
        The world's :class:`~ftastar.world.validity.Occupancy` of ``blocked_padded``
        (built here if not given).
    """

    def __init__(self, grid: VoxelGrid, blocked_padded: np.ndarray, connectivity: int = 26,
                 occupancy: V.Occupancy | None = None):
        if blocked_padded.shape != grid.padded_shape or blocked_padded.dtype != np.uint8:
            raise ValueError("blocked_padded must be uint8 with the grid's padded shape")
        self.grid = grid
        self.blocked = blocked_padded
        self.occupancy = occupancy if occupancy is not None else V.make_occupancy(grid, blocked_padded)
        self._flat = self.occupancy.blocked
        self.connectivity = connectivity
        self.offsets, self.deltas, self.lengths, self.boxmask, self.nbr27 = K.move_tables(
            grid.padded_shape, grid.resolution, connectivity
        )
        self._g: np.ndarray | None = None
        self._stamp: np.ndarray | None = None
        self._parent: np.ndarray | None = None
        self._gen = 0
        self._heap = (np.empty(1 << 16), np.empty(1 << 16, dtype=np.int64))
        self._octile = K.octile_constants(grid.resolution)
        self._dummy = np.zeros(1, dtype=np.float32)

    # buffers are allocated lazily so that worlds that are never searched stay small
    def _buffers(self):
        if self._g is None:
            n = self.grid.n_padded
            self._g = np.empty(n, dtype=np.float64)
            self._stamp = np.zeros(n, dtype=np.uint32)
            self._parent = np.empty(n, dtype=np.uint8)
        self._gen += 1
        if 2 * self._gen + 1 >= 2**32:
            self._stamp[:] = 0
            self._gen = 1
        return self._g, self._stamp, self._parent

    def is_free_voxel(self, ijk) -> np.ndarray:
        idx = self.grid.padded_flat_index(ijk)
        return self._flat[idx] == 0

    def search(
        self,
        start_ijk,
        goal_ijk,
        cost: CostModel | None = None,
        max_expansions: int | None = None,
    ) -> SearchOutcome:
        """One A* query between two free voxels."""
        cost = cost or CostModel()
        s = int(self.grid.padded_flat_index(start_ijk)[0])
        gl = int(self.grid.padded_flat_index(goal_ijk)[0])
        g, stamp, parent = self._buffers()
        if cost.mode != K.COST_DISTANCE:
            if cost.node_cost is None or cost.node_cost.shape != self.grid.padded_shape:
                raise ValueError("this cost model needs a padded float32 node_cost field")
            field = cost.node_cost.reshape(-1)
        else:
            field = self._dummy
        limit = np.int64(max_expansions if max_expansions else np.iinfo(np.int64).max)
        params = np.asarray(cost.params, dtype=np.float64)
        state = np.zeros(K.N_STATE, dtype=np.int64)
        t0 = time.perf_counter()
        while True:
            # one chunk of expansions with signals held back; a pending Ctrl-C is delivered between chunks
            # (KeyboardInterrupt), and the query's state (this generation's buffers, heap, counters) is
            # simply abandoned: the next query takes a new generation
            with deferred_signals():
                status, goal_cost, hk, hn = K.astar_kernel(
                    self.occupancy, s, gl, self.offsets, self.deltas, self.lengths, self.boxmask, self.nbr27,
                    self._octile, int(cost.mode), field, params, int(cost.heuristic), float(cost.heuristic_weight),
                    g, stamp, parent, self._gen, *self._heap, state, limit, CHUNK_EXPANSIONS,
                )
            self._heap = (hk, hn)
            if status != K.ST_MORE:
                break
        expanded = int(state[K.S_EXPANDED])
        if status == 1:
            flat = K.reconstruct(parent, self.offsets, s, gl, int(expanded) + 1)
            voxels = self.grid.padded_flat_to_voxel(flat)
        else:
            voxels = np.empty((0, 3), dtype=np.int64)
        dt = time.perf_counter() - t0
        name = {1: "found", 0: "no_path", -1: "limit"}[int(status)]
        return SearchOutcome(name, float(goal_cost) if status == 1 else float("inf"), int(expanded), voxels, dt)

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
    ``world.caches.clear()`` releases the search buffers).
    """
    cache = world.caches.search_spaces
    sp = cache.get(connectivity)
    if sp is None or sp.blocked is not world.blocked:
        sp = GridSearchSpace(world.grid, world.blocked, connectivity, occupancy=world.occupancy)
        cache[connectivity] = sp
    return sp
