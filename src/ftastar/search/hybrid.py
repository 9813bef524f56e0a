"""Python face of the Hybrid-A* kernel: the lattice of motion primitives, growable state storage, one query.

See :mod:`.hybrid_kernel` for the search itself.  :class:`Lattice` says how the
vehicle's state space is discretised; :func:`hybrid_search` runs one query in
chunks (signals are delivered between them), fills field blocks the kernel asks
for, grows the state arrays within the memory budget, hands analytic-expansion
candidates to a caller-supplied ``shot`` function, and rebuilds the path.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..world import validity as V
from . import hybrid_kernel as K
from .interrupt import deferred_signals

#: Expansions per compiled call (signals are delivered between calls).
CHUNK_EXPANSIONS = 1 << 13

#: Bytes per stored state: pose (4 float64), level (int8), g (float64), parent (int32),
#: primitive (int8), closed (uint8); plus at least two hash slots (int64 + int32) and a heap entry.
BYTES_PER_STATE = 4 * 8 + 1 + 8 + 4 + 1 + 1 + 2 * 12 + 12


@dataclass(frozen=True)
class Lattice:
    """The discretisation of the vehicle's state space and its motion primitives.

    Attributes
    ----------
    turning_radius_m : float
        Bound on the 3D radius of curvature, metres.
    pitch_max_rad : float
        Bound on the flight-path angle, radians.
    heading_bins : int
        Heading cells per turn.
    pitch_levels : int
        Flight-path-angle levels on each side of level flight (pitch ``k * pitch_max / pitch_levels``).
    primitive_length_m : float
        3D arc length of every primitive, metres.
    sample_step_m : float
        Largest spacing of a primitive's collision-checked samples, metres.
    cell_m : tuple of 3 float
        Edge lengths of a position cell, metres.
    steer_levels : int
        Turn rates per primitive family: 3 (hard left, straight, hard right) or 5 (with half turns).
    """

    turning_radius_m: float
    pitch_max_rad: float
    heading_bins: int
    pitch_levels: int
    primitive_length_m: float
    sample_step_m: float
    cell_m: tuple[float, float, float]
    steer_levels: int = 3

    @property
    def pitch_step_rad(self) -> float:
        return self.pitch_max_rad / self.pitch_levels if self.pitch_levels else 0.0

    @property
    def n_sub(self) -> int:
        return max(1, math.ceil(self.primitive_length_m / self.sample_step_m - 1e-9))

    def primitives(self) -> np.ndarray:
        """``(2 n + 1, n_prims, 4)``: per pitch level, ``(omega, q, next level, valid)`` of each primitive.

        ``omega`` (rad/m) is the heading rate per metre of 3D arc, ``q`` (rad/m) the pitch rate;
        a turn at full steer takes ``omega = sqrt(rho^-2 - q^2)``, so the 3D curvature is <= 1 / rho.
        """
        n = self.pitch_levels
        steer = np.linspace(-1.0, 1.0, self.steer_levels)
        dks = (-1, 0, 1) if n else (0,)
        out = np.zeros((2 * n + 1, len(steer) * len(dks), 4))
        inv = 1.0 / self.turning_radius_m
        for lev in range(2 * n + 1):
            p = 0
            for dk in dks:
                q = dk * self.pitch_step_rad / self.primitive_length_m
                w = math.sqrt(max(inv * inv - q * q, 0.0))
                for s in steer:
                    nxt = lev + dk
                    out[lev, p] = (s * w, q, nxt, 1.0 if 0 <= nxt <= 2 * n else 0.0)
                    p += 1
        return out


@dataclass
class HybridOutcome:
    """One Hybrid-A* query: ``status`` ``"found"``, ``"no_path"`` (lattice exhausted) or ``"limit"``.

    ``samples`` (M, 5) are ``x, y, z, heading, pitch`` from the start to the goal (the
    primitives, then the analytic shot); ``nodes`` (n, 3) the lattice states on the way.
    """

    status: str
    reason: str = ""
    samples: np.ndarray = field(default_factory=lambda: np.empty((0, 5)))
    nodes: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    cost: float = math.inf
    expanded: int = 0
    states: int = 0
    replaced: int = 0
    shots: int = 0
    shot_time_s: float = 0.0
    field_fill_s: float = 0.0
    state_bytes: int = 0
    search_time_s: float = 0.0


class _Storage:
    """The kernel's growable arrays (states, hash table, heap)."""

    def __init__(self, cap: int = 1 << 12):
        self.alloc(cap)

    def alloc(self, cap: int) -> None:
        self.sx, self.sy, self.sz, self.sh = (np.empty(cap) for _ in range(4))
        self.sk = np.empty(cap, dtype=np.int8)
        self.sg = np.empty(cap)
        self.spar = np.empty(cap, dtype=np.int32)
        self.sprim = np.empty(cap, dtype=np.int8)
        self.sclosed = np.empty(cap, dtype=np.uint8)
        self.hkeys = np.full(4 * cap, -1, dtype=np.int64)
        self.hvals = np.empty(4 * cap, dtype=np.int32)
        self.hk = np.empty(2 * cap)
        self.hn = np.empty(2 * cap, dtype=np.int32)

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in self.arrays()) + self.hk.nbytes + self.hn.nbytes

    def arrays(self) -> tuple:
        return (self.sx, self.sy, self.sz, self.sh, self.sk, self.sg, self.spar, self.sprim, self.sclosed,
                self.hkeys, self.hvals)

    def grow(self, n_states: int, heap_size: int) -> None:
        cap = 2 * self.sx.shape[0]

        def bigger(a, n):
            b = np.empty(n, dtype=a.dtype)
            b[: a.shape[0]] = a
            return b

        for name in ("sx", "sy", "sz", "sh", "sk", "sg", "spar", "sprim", "sclosed"):
            setattr(self, name, bigger(getattr(self, name), cap))
        self.hkeys, self.hvals = K.grow_hash(self.hkeys, self.hvals, 4 * cap)
        self.hk = bigger(self.hk[:heap_size], 2 * cap)
        self.hn = bigger(self.hn[:heap_size], 2 * cap)


def hybrid_search(
    occupancy: V.Occupancy,
    lattice: Lattice,
    start_m: np.ndarray,
    start_headings: np.ndarray,
    goal_m: np.ndarray,
    goal_heading_rad: float | None,
    shot: Callable[[np.ndarray], tuple[np.ndarray, float] | None],
    *,
    field_source: Any = None,
    lam: float = 0.0,
    holonomic: Any = None,
    heuristic_weight: float = 1.0,
    shot_every: int = 50,
    shot_near: int = 5,
    shot_radius_m: float = 0.0,
    refine_expansions: int | None = None,
    max_expansions: int | None = None,
    deadline: float = math.inf,
    max_state_bytes: int | None = None,
) -> HybridOutcome:
    """One Hybrid-A* query from ``start_m`` (one state per heading of ``start_headings``) to ``goal_m``.

    Parameters
    ----------
    occupancy : Occupancy
        The inflated world.
    lattice : Lattice
        Primitives and cells.
    start_m, goal_m : ndarray (3,)
        Metres.
    start_headings : ndarray
        Headings (rad) of the start states (one, or one per heading bin when free).
    goal_heading_rad : float or None
        Required heading at the goal (None = free).
    shot : callable
        ``shot(pose5) -> (samples (M, 5), cost) or None``: the analytic expansion from a
        level state ``(x, y, z, heading, 0)`` to the goal, collision-checked by the caller.
    field_source : SafetyField, optional
        The unit field ``E`` of the cost ``(1 + lam E) ds`` (``view()``, ``fill_blocks``).
    lam : float
        Weight of the field in the cost.
    holonomic : HolonomicHeuristic, optional
        The obstacle-aware bound (None: Dubins bound only).
    heuristic_weight : float
        Weighted A* factor (1 = admissible search).
    shot_every, shot_near, shot_radius_m :
        Analytic expansion from a level state facing the goal whose straight line to it is free:
        at most once every ``shot_every`` expansions (``shot_near`` within ``shot_radius_m``).
    refine_expansions : int, optional
        Once a path is found whose cost the queue may still beat, expand at most this many
        more states looking for a cheaper one (None: until the queue proves it).
    max_expansions, deadline, max_state_bytes :
        Budgets (expansions; ``time.perf_counter()`` deadline; bytes of state and field).
    """
    t0 = time.perf_counter()
    occ = occupancy
    lat_cell = np.asarray(lattice.cell_m, dtype=np.float64)
    origin = np.asarray(occ.origin, dtype=np.float64)
    upper = origin + np.asarray(occ.shape) * np.asarray(occ.resolution)
    ncell = np.ceil((upper - origin) / lat_cell).astype(np.int64) + 1
    prims = lattice.primitives()
    zero_level = lattice.pitch_levels
    geo = np.zeros(K.N_GEO)
    geo[K.G_LEN] = lattice.primitive_length_m
    geo[K.G_DGAMMA] = lattice.pitch_step_rad
    geo[K.G_RH2] = lattice.turning_radius_m * math.cos(lattice.pitch_max_rad) ** 2
    geo[K.G_SINPM] = math.sin(lattice.pitch_max_rad) if lattice.pitch_levels else 0.0
    geo[K.G_GX:K.G_GZ + 1] = goal_m
    geo[K.G_GHEAD] = math.nan if goal_heading_rad is None else float(goal_heading_rad)
    geo[K.G_HW] = heuristic_weight
    geo[K.G_LAM] = lam
    geo[K.G_SHOT_R] = shot_radius_m
    geo[K.G_BEST] = math.inf
    lat = np.zeros(K.N_LAT, dtype=np.int64)
    lat[K.L_NSUB] = lattice.n_sub
    lat[K.L_NHEAD] = lattice.heading_bins
    lat[K.L_NLEV] = 2 * lattice.pitch_levels + 1
    lat[K.L_NCX:K.L_NCZ + 1] = ncell
    lat[K.L_SHOT_EVERY] = shot_every
    lat[K.L_SHOT_NEAR] = shot_near
    use_field = field_source is not None and lam > 0.0
    lat[K.L_USE_FIELD] = int(use_field)
    if holonomic is not None:
        lat[K.L_USE_H1] = 1
        hdist, hcorr, horg, hcell = holonomic.dist, holonomic.corr, holonomic.origin, holonomic.cell
    else:
        hdist, hcorr, horg, hcell = np.zeros((1, 1, 1)), np.zeros((1, 1, 1)), origin, np.ones(3)
    fld = field_source.view() if use_field else V.dense_field_view(np.zeros((1, 1, 1), dtype=np.float32))
    store = _Storage()
    cnt = np.zeros(K.N_COUNTERS, dtype=np.int64)
    K.seed_states(store.sx, store.sy, store.sz, store.sh, store.sk, store.sg, store.spar, store.sprim, store.sclosed,
                  store.hkeys, store.hvals, store.hk, store.hn, cnt, np.asarray(start_m, dtype=np.float64),
                  np.asarray(start_headings, dtype=np.float64), zero_level, origin, lat_cell, geo, lat, hdist, hcorr,
                  horg, hcell)
    limit = np.int64(max_expansions if max_expansions else np.iinfo(np.int64).max)
    out = HybridOutcome("no_path")
    found_state, found_shot = -1, None
    while True:
        sx, sy, sz, sh, sk, sg, spar, sprim, sclosed, hkeys, hvals = store.arrays()
        with deferred_signals():
            status, u = K.hybrid_kernel(occ, fld, prims, sx, sy, sz, sh, sk, sg, spar, sprim, sclosed, hkeys, hvals,
                                        store.hk, store.hn, cnt, origin, lat_cell, geo, lat, hdist, hcorr, horg,
                                        hcell, limit, CHUNK_EXPANSIONS)
        if status == K.ST_SHOT:
            ts = time.perf_counter()
            res = shot(np.array([store.sx[u], store.sy[u], store.sz[u], store.sh[u], 0.0]))
            out.shot_time_s += time.perf_counter() - ts
            cnt[K.C_SHOT_FAILS] = cnt[K.C_SHOT_FAILS] + 1 if res is None else 0
            if res is not None:
                total = float(store.sg[u]) + res[1]
                if total < geo[K.G_BEST]:
                    found_state, found_shot = u, res
                    geo[K.G_BEST] = total
                    if refine_expansions is not None:
                        limit = min(limit, np.int64(cnt[K.C_EXPANDED] + refine_expansions))
                if total <= store.hk[0] * (1.0 + 1e-12):  # nothing left in the queue can beat it
                    break
        elif status == K.ST_BEST:
            break
        elif status == K.ST_NEED_FIELD:
            field_bytes = int(getattr(field_source, "bytes", 0))
            if max_state_bytes is not None and field_bytes + store.nbytes > max_state_bytes:
                out.status, out.reason = "limit", "memory"
                break
            tf = time.perf_counter()
            field_source.fill_blocks(V.needed_blocks(fld))
            out.field_fill_s += time.perf_counter() - tf
            fld = field_source.view()
        elif status == K.ST_NEED_SPACE:
            field_bytes = int(getattr(field_source, "bytes", 0)) if use_field else 0
            if max_state_bytes is not None and field_bytes + 2 * store.nbytes > max_state_bytes:
                out.status, out.reason = "limit", "memory"
                break
            store.grow(int(cnt[K.C_STATES]), int(cnt[K.C_HEAP]))
        elif status == K.ST_LIMIT:
            out.status, out.reason = "limit", "expansions"
            if found_state >= 0:
                out.reason = "refinement"  # the incumbent is returned
            break
        elif status == K.ST_NO_PATH:
            break
        if time.perf_counter() > deadline:
            out.status, out.reason = "limit", "time"
            break
    out.expanded = int(cnt[K.C_EXPANDED])
    out.states = int(cnt[K.C_STATES])
    out.replaced = int(cnt[K.C_REPLACED])
    out.shots = int(cnt[K.C_SHOTS])
    out.state_bytes = store.nbytes
    if found_state >= 0 and found_shot is not None:
        chain = []
        v = found_state
        while v >= 0:
            chain.append(v)
            v = int(store.spar[v])
        chain.reverse()
        pieces = []
        for a, b in itertools.pairwise(chain):
            k = int(store.sk[a])
            omega, q = prims[k, store.sprim[b], 0], prims[k, store.sprim[b], 1]
            S = K.primitive_samples(store.sx[a], store.sy[a], store.sz[a], store.sh[a],
                                    (k - zero_level) * lattice.pitch_step_rad, omega, q,
                                    lattice.primitive_length_m, lattice.n_sub)
            pieces.append(S[:-1])
        shot_samples, shot_cost = found_shot
        pieces.append(shot_samples)
        out.samples = np.vstack(pieces)
        out.nodes = np.column_stack([store.sx[chain], store.sy[chain], store.sz[chain]])
        out.cost = float(store.sg[found_state]) + float(shot_cost)
        out.status = "found"
    out.search_time_s = time.perf_counter() - t0
    return out
