"""Ant colony optimisation on the voxel graph: classic ACO (Ant System) and EACO.

Both colonies walk the 26-connected voxel graph of the *inflated* occupancy
(``world.blocked``) under the same no-corner-cutting rule as A* (a move is
legal only if every voxel of the bounding box of its two end voxels is free;
:func:`ftastar.search.kernel.move_tables`).  An ant starts in the start voxel
and, at voxel i, moves to a legal neighbour j it has not visited yet (its tabu
list) with probability

    p_ij  ~  tau_j^alpha * eta_ij^beta ,

until it reaches the goal voxel, runs out of moves (dead end) or exceeds
``max_steps``.  The heuristic is the inverse distance to the goal,
``eta = 1 / d_jG``.  On a 400-voxel world the ratio of ``1/d`` between
neighbours is within 0.4 % far from the goal, so plain ``(1/d)^beta`` hardly
steers the ants there (they random-walk); the default ``heuristic="scaled"``
therefore raises ``1/d_jG`` to the distance-adaptive power ``d_iG / l``
(``l`` = voxel edge): ``eta_ij = (d_iG / d_jG)^(d_iG / l)``, which tends to
``exp((d_iG - d_jG) / l)`` far from the goal -- the same preference for goal
progress at every scale.  ``heuristic="inverse"`` is the literal ``1/d_jG``.

Pheromone is kept per voxel (the ants' decisions are "which voxel next").  A
dense float array would need 4-8 bytes per voxel (256-512 MB for 400^3) and a
full pass per evaporation; instead it lives in an open-addressing hash table
(numpy arrays, compiled probing) holding only voxels some ant has visited --
typically well under 1 % of the grid.  Voxels never visited carry one shared
value that evaporates (and, for EACO, is clipped) exactly like a stored one, so
the table is an exact representation of the dense field.  The table's entry
count is the planner's node count: distinct voxels visited by all ants.

**ACO** -- the Ant System (Dorigo, Maniezzo & Colorni 1996; Dorigo 1992):
random-proportional rule, every ant that reaches the goal deposits ``q / L``
on its voxels, evaporation ``tau <- (1 - rho) tau`` everywhere, initial
pheromone ``tau0 = q / L0`` (``L0`` = straight-line start-goal distance); ants
in dead ends die.  The answer is the shortest ant path (voxel centres).

**EACO** -- an enhanced colony combining published improvements:

1. MAX-MIN Ant System (Stuetzle & Hoos 2000): only the iteration-best ant
   deposits (the global-best one every ``global_best_period`` iterations),
   pheromone clipped to ``[tau_min, tau_max]`` with ``tau_max = 1 / (rho L_best)``
   and ``tau_min`` from their ``p_best`` formula, trails initialised to
   ``tau_max``.
2. The pseudo-random-proportional rule of Ant Colony System (Dorigo &
   Gambardella 1997): with probability ``q0`` an ant takes the best-weighted
   move, otherwise it samples as above.
3. Dead-end backtracking: an ant without a legal unvisited neighbour steps back
   along its path (the dead voxel stays tabu) instead of dying -- one of the
   usual remedies for deadlocked ants in grid ACO path planning (the other,
   discarding them, is what the classic colony does); backtracking steps count
   against ``max_steps``.
4. Path shortening of each iteration's best path by line-of-sight pruning
   (string pulling as in post-smoothed A*, Botea et al. 2004; any-angle
   paths, Daniel et al. 2010): from each kept vertex jump to the farthest later
   vertex whose segment is free under the exact voxel traversal.  The answer
   is the shortest pruned path.

All ant walks of an iteration run in one compiled call (per-ant splitmix64
streams seeded from ``numpy.random.default_rng(seed)``), so an iteration
budget gives the same result for the same seed; a time budget does not.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from numba import njit

from ..numba_cache import key_cache_on_sources
from ..path.prune import prune_indices
from ..search.kernel import move_tables
from ..world.validity import ZERO_FIELD, free_mask27
from .base import PlanningProblem, PlanResult
from .common import MAX_TIME, SEED, BudgetedPlanner, budget_spent, max_iterations, resolve_seed
from .params import Param, ParamSet
from .registry import register

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("aco.py", "ompl_bridge.py", "ompl_common.py", "rrt.py", "../world/validity.py"))

HEUR_SCALED = 0
HEUR_INVERSE = 1
HEURISTICS = {"scaled": HEUR_SCALED, "inverse": HEUR_INVERSE}

ST_RUN, ST_GOAL, ST_DEAD, ST_STEPS = 0, 1, 2, 3


# ------------------------------------------------------------------ compiled helpers
@njit(cache=True, inline="always")
def _hash(v, mask):
    h = np.uint64(v) * np.uint64(0x9E3779B97F4A7C15)
    return np.int64((h >> np.uint64(29)) & np.uint64(mask))


@njit(cache=True)
def _ht_get(keys, vals, v, default):
    mask = keys.shape[0] - 1
    i = _hash(v, mask)
    while True:
        k = keys[i]
        if k == v:
            return vals[i]
        if k == -1:
            return default
        i = (i + 1) & mask


@njit(cache=True)
def _ht_slot(keys, v):
    mask = keys.shape[0] - 1
    i = _hash(v, mask)
    while True:
        k = keys[i]
        if k == v or k == -1:
            return i
        i = (i + 1) & mask


@njit(cache=True)
def _ht_rehash(keys, vals, new_cap):
    nk = np.full(new_cap, -1, np.int64)
    nv = np.zeros(new_cap)
    for i in range(keys.shape[0]):
        if keys[i] != -1:
            s = _ht_slot(nk, keys[i])
            nk[s] = keys[i]
            nv[s] = vals[i]
    return nk, nv


@njit(cache=True, inline="always")
def _tabu_has(tk, ts, gen, v):
    mask = tk.shape[0] - 1
    i = _hash(v, mask)
    while ts[i] == gen:
        if tk[i] == v:
            return True
        i = (i + 1) & mask
    return False


@njit(cache=True, inline="always")
def _tabu_add(tk, ts, gen, v):
    mask = tk.shape[0] - 1
    i = _hash(v, mask)
    while ts[i] == gen:
        if tk[i] == v:
            return
        i = (i + 1) & mask
    tk[i] = v
    ts[i] = gen


@njit(cache=True, inline="always")
def _rand(state, a):
    """splitmix64 (Steele et al. 2014) step of stream a; uniform in [0, 1)."""
    z = state[a] + np.uint64(0x9E3779B97F4A7C15)
    state[a] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _walk_ants(occ, offsets, deltas, boxmask, nbr27, res, start, goal,
               ph_keys, ph_vals, tau_abs, alpha, beta, heur, q0, backtrack, max_steps, lunit,
               rstate, paths, plen, status, tk, ts, gen0):
    """Walk every ant of one iteration.  Returns the last tabu generation used."""
    _, ny, nz = occ.shape
    py = ny + 2
    pz = nz + 2
    n_ants = paths.shape[0]
    n_moves = offsets.shape[0]
    cm = np.empty(n_moves, np.int64)
    cw = np.empty(n_moves)
    pyz = py * pz
    gx = goal // pyz
    gy = (goal // pz) % py
    gz = goal % pz
    for a in range(n_ants):
        gen = gen0 + a + 1
        cur = start
        paths[a, 0] = start
        n = 1
        _tabu_add(tk, ts, gen, start)
        st = ST_RUN
        steps = 0
        while True:
            if cur == goal:
                st = ST_GOAL
                break
            if steps >= max_steps:
                st = ST_STEPS
                break
            ux = cur // pyz
            uy = (cur // pz) % py
            uz = cur % pz
            free = free_mask27(occ, ux, uy, uz)  # padded coordinates are the store's tiled coordinates
            ex = (ux - gx) * res[0]
            ey = (uy - gy) * res[1]
            ez = (uz - gz) * res[2]
            di = math.sqrt(ex * ex + ey * ey + ez * ez)
            ldi = math.log(di)
            nc = 0
            pick = -1
            for m in range(n_moves):
                bm = boxmask[m]
                if (free & bm) != bm:
                    continue
                v = cur + offsets[m]
                if _tabu_has(tk, ts, gen, v):
                    continue
                if v == goal:
                    pick = m
                    break
                fx = ex + deltas[m, 0] * res[0]
                fy = ey + deltas[m, 1] * res[1]
                fz = ez + deltas[m, 2] * res[2]
                dj = math.sqrt(fx * fx + fy * fy + fz * fz)
                if heur == HEUR_SCALED:
                    lh = (di / lunit) * (ldi - math.log(dj))
                else:
                    lh = -math.log(dj)
                tau = _ht_get(ph_keys, ph_vals, v, tau_abs)
                cw[nc] = alpha * math.log(tau) + beta * lh
                cm[nc] = m
                nc += 1
            if pick < 0:
                if nc == 0:
                    if backtrack and n > 1:
                        n -= 1
                        cur = paths[a, n - 1]
                        steps += 1
                        continue
                    st = ST_DEAD
                    break
                mx = cw[0]
                bi = 0
                for c in range(1, nc):
                    if cw[c] > mx:
                        mx = cw[c]
                        bi = c
                if q0 > 0.0 and _rand(rstate, a) < q0:
                    pick = cm[bi]
                else:
                    tot = 0.0
                    for c in range(nc):
                        cw[c] = math.exp(cw[c] - mx)
                        tot += cw[c]
                    r = _rand(rstate, a) * tot
                    pick = cm[nc - 1]
                    acc = 0.0
                    for c in range(nc):
                        acc += cw[c]
                        if r < acc:
                            pick = cm[c]
                            break
            cur = cur + offsets[pick]
            paths[a, n] = cur
            n += 1
            _tabu_add(tk, ts, gen, cur)
            steps += 1
        plen[a] = n
        status[a] = st
    return gen0 + n_ants


@njit(cache=True)
def _path_lengths(paths, plen, py, pz, res):
    out = np.zeros(paths.shape[0])
    pyz = py * pz
    for a in range(paths.shape[0]):
        s = 0.0
        for i in range(1, plen[a]):
            u = paths[a, i - 1]
            v = paths[a, i]
            dx = (v // pyz - u // pyz) * res[0]
            dy = ((v // pz) % py - (u // pz) % py) * res[1]
            dz = (v % pz - u % pz) * res[2]
            s += math.sqrt(dx * dx + dy * dy + dz * dz)
        out[a] = s
    return out


@njit(cache=True)
def _register(ph_keys, ph_vals, paths, plen, tau_abs):
    """Insert every visited voxel (value = the shared unvisited value); returns new entries."""
    added = 0
    for a in range(paths.shape[0]):
        for i in range(plen[a]):
            v = paths[a, i]
            s = _ht_slot(ph_keys, v)
            if ph_keys[s] == -1:
                ph_keys[s] = v
                ph_vals[s] = tau_abs
                added += 1
    return added


@njit(cache=True)
def _evaporate(ph_keys, ph_vals, factor, lo, hi):
    for i in range(ph_keys.shape[0]):
        if ph_keys[i] != -1:
            t = ph_vals[i] * factor
            if t < lo:
                t = lo
            elif t > hi:
                t = hi
            ph_vals[i] = t


@njit(cache=True)
def _deposit(ph_keys, ph_vals, path, n, amount, hi):
    for i in range(n):
        s = _ht_slot(ph_keys, path[i])
        t = ph_vals[s] + amount
        ph_vals[s] = t if t < hi else hi


@njit(cache=True)
def _deposit_successful(ph_keys, ph_vals, paths, plen, status, L, q):
    for a in range(paths.shape[0]):
        if status[a] == ST_GOAL:
            d = q / L[a]
            for i in range(plen[a]):
                s = _ht_slot(ph_keys, paths[a, i])
                ph_vals[s] += d


# ------------------------------------------------------------------ python driver
def _pow2_at_least(n: int) -> int:
    return 1 << max(4, int(math.ceil(math.log2(max(n, 2)))))


def _history(its, lens, k=12):
    n = len(its)
    if n <= k:
        sel = list(range(n))
    else:
        sel = sorted(set(np.unique(np.round(np.geomspace(1, n, k)).astype(int) - 1).tolist()) | {0, n - 1})
    return [{"iteration": int(its[i]), "length_m": round(float(lens[i]), 3)} for i in sel]


_COLONY_PARAMS = ParamSet(
    Param("n_ants", "int", 30, "ants per iteration", lo=1),
    max_iterations(100, "colony iterations"),
    replace(MAX_TIME, default=60.0),
    Param("alpha", "float", 1.0, "pheromone exponent", lo=0.0),
    Param("beta", "float", 2.0, "heuristic exponent", lo=0.0),
    Param("rho", "float", 0.5, "evaporation rate", lo=0.0, hi=1.0, lo_open=True),
    Param("q", "float", 1.0, "deposit constant (an ant of length L deposits q / L per voxel)", lo=0.0, lo_open=True),
    Param("max_steps", "int", None, "moves per ant; null = 4 x Chebyshev start-goal voxel distance + 200", lo=1,
          optional=True),
    Param("heuristic", "str", "scaled", "inverse = 1/d_jG; scaled = (d_iG/d_jG)^(d_iG/l) (module docs)",
          choices=("scaled", "inverse")),
    SEED,
)


class _ColonyPlanner(BudgetedPlanner):
    enhanced = False

    def solve(self, problem: PlanningProblem, t0: float) -> PlanResult:
        w = problem.world
        g = w.grid
        _, py, pz = g.padded_shape
        occ = w.occupancy
        offsets, deltas, _lengths, boxmask, nbr27 = move_tables(g.padded_shape, g.resolution, 26)
        res = g.resolution.astype(np.float64)
        sv = g.world_to_voxel(problem.start_m[None])[0]
        gv = g.world_to_voxel(problem.goal_m[None])[0]
        start = int(g.padded_flat_index(sv)[0])
        goal = int(g.padded_flat_index(gv)[0])
        cheb = int(np.abs(sv - gv).max())
        max_steps = self.max_steps if self.max_steps is not None else 4 * cheb + 200
        lunit = float(res.min())
        L0 = max(float(np.linalg.norm((gv - sv) * res)), lunit)

        # pheromone table
        cap = _pow2_at_least(4 * self.n_ants * (max_steps + 1))
        cap = max(cap, 1 << 16)
        ph_keys = np.full(cap, -1, np.int64)
        ph_vals = np.zeros(cap)
        count = 0
        # per-ant tabu tables (stamped, never cleared)
        tcap = _pow2_at_least(4 * (max_steps + 1))
        tk = np.zeros(tcap, np.int64)
        ts = np.zeros(tcap, np.int64)
        gen = 0
        paths = np.empty((self.n_ants, max_steps + 1), np.int64)
        plen = np.empty(self.n_ants, np.int64)
        status = np.empty(self.n_ants, np.int64)

        if self.enhanced:
            tau_max = self.q / (self.rho * L0)
            tau_min = self._tau_min(tau_max, cheb)
            tau_abs = tau_max
        else:
            tau_abs = self.q / L0
            tau_min, tau_max = 0.0, np.inf
        q0 = self.q0 if self.enhanced else 0.0

        # compile (or load) every kernel outside the time budget: zero-ant calls
        _walk_ants(occ, offsets, deltas, boxmask, nbr27, res, start, goal, ph_keys, ph_vals, tau_abs,
                   self.alpha, self.beta, HEURISTICS[self.heuristic], q0, self.enhanced and self.backtrack,
                   max_steps, lunit, np.zeros(0, np.uint64), paths[:0], plen[:0], status[:0], tk, ts, gen)
        _path_lengths(paths[:0], plen[:0], py, pz, res)
        _register(ph_keys, ph_vals, paths[:0], plen[:0], tau_abs)
        _evaporate(ph_keys[:0], ph_vals[:0], 1.0, 0.0, np.inf)
        _deposit(ph_keys, ph_vals, paths[0, :0], 0, 0.0, np.inf)
        _deposit_successful(ph_keys, ph_vals, paths[:0], plen[:0], status[:0], np.zeros(0), self.q)
        _ht_rehash(np.full(16, -1, np.int64), np.zeros(16), 16)
        two = np.vstack([problem.start_m, problem.start_m])
        prune_indices(occ, ZERO_FIELD, False, two, 0.0)

        seed = resolve_seed(problem, self.seed)
        rng = np.random.default_rng(seed)
        best_len = np.inf
        best_path = None  # flat voxel indices (raw ant path) of the global best
        best_wp = None  # answer waypoints
        best_answer_len = np.inf
        hist_it, hist_len = [], []
        n_success = 0
        n_walks = 0
        last_rate = 0.0
        best_iteration = None
        it = 0
        raw_len_of_answer = None
        t_search = time.perf_counter()
        while True:
            if budget_spent(it, t_search, self.max_iterations, self.max_time_s):
                break
            rstate = rng.integers(0, 2**63, size=self.n_ants, dtype=np.int64).astype(np.uint64)
            gen = _walk_ants(occ, offsets, deltas, boxmask, nbr27, res, start, goal,
                             ph_keys, ph_vals, tau_abs, self.alpha, self.beta, HEURISTICS[self.heuristic], q0,
                             self.enhanced and self.backtrack, max_steps, lunit, rstate, paths, plen, status, tk, ts, gen)
            L = _path_lengths(paths, plen, py, pz, res)
            ok = status == ST_GOAL
            n_ok = int(ok.sum())
            n_success += n_ok
            n_walks += self.n_ants
            last_rate = n_ok / self.n_ants
            # table growth before inserting this iteration's voxels
            need = count + int(plen.sum())
            if 2 * need > cap:
                cap = _pow2_at_least(2 * need)
                ph_keys, ph_vals = _ht_rehash(ph_keys, ph_vals, cap)
            count += int(_register(ph_keys, ph_vals, paths, plen, tau_abs))
            ib = int(np.argmin(np.where(ok, L, np.inf))) if n_ok else -1
            improved = False
            if ib >= 0:
                if L[ib] < best_len:
                    best_len = float(L[ib])
                    best_path = paths[ib, : plen[ib]].copy()
                cand_wp = self._waypoints(problem, paths[ib, : plen[ib]])
                cand_len = float(np.linalg.norm(np.diff(cand_wp, axis=0), axis=1).sum())
                if cand_len < best_answer_len - 1e-9:
                    best_answer_len = cand_len
                    best_wp = cand_wp
                    raw_len_of_answer = float(L[ib])
                    best_iteration = it
                    improved = True
            # pheromone update
            if self.enhanced:
                if best_path is not None:
                    tau_max = self.q / (self.rho * best_len)
                    tau_min = self._tau_min(tau_max, int(len(best_path)) - 1)
                _evaporate(ph_keys, ph_vals, 1.0 - self.rho, tau_min, tau_max)
                tau_abs = min(max(tau_abs * (1.0 - self.rho), tau_min), tau_max)
                use_gb = best_path is not None and (ib < 0 or (it + 1) % self.global_best_period == 0)
                if use_gb and best_path is not None:
                    _deposit(ph_keys, ph_vals, best_path, len(best_path), self.q / best_len, tau_max)
                elif ib >= 0:
                    _deposit(ph_keys, ph_vals, paths[ib], int(plen[ib]), self.q / float(L[ib]), tau_max)
            else:
                _evaporate(ph_keys, ph_vals, 1.0 - self.rho, 0.0, np.inf)
                tau_abs *= 1.0 - self.rho
                if n_ok:
                    _deposit_successful(ph_keys, ph_vals, paths, plen, status, L, self.q)
            if improved:
                hist_it.append(it)
                hist_len.append(best_answer_len)
            it += 1
        search_time = time.perf_counter() - t_search
        stats = {
            "iterations": it,
            "n_ants": self.n_ants,
            "ants_walked": n_walks,
            "success_rate": n_success / n_walks if n_walks else 0.0,
            "success_rate_last_iteration": last_rate,
            "best_iteration": best_iteration,
            "best_length_history": _history(hist_it, hist_len),
            "max_steps": max_steps,
            "heuristic": self.heuristic,
            "pheromone_table_entries": count,
            "pheromone_table_capacity": int(cap),
            "seed": seed,
        }
        if best_wp is None:
            budget = []
            if self.max_iterations is not None:
                budget.append(f"{self.max_iterations} iterations")
            if self.max_time_s is not None:
                budget.append(f"{self.max_time_s:g} s")
            return PlanResult(self.name, "limit", expanded_nodes=count, search_time_s=search_time,
                              total_time_s=time.perf_counter() - t0, stats=stats,
                              message=f"no ant reached the goal within the budget ({' / '.join(budget)}; "
                                      f"{n_walks} ants, max_steps {max_steps})")
        stats["raw_ant_path_length_m"] = raw_len_of_answer
        stats["best_raw_ant_path_length_m"] = best_len
        return PlanResult(self.name, "found", best_wp, expanded_nodes=count, search_time_s=search_time,
                          total_time_s=time.perf_counter() - t0, stats=stats)

    def _waypoints(self, problem, flat_path):
        g = problem.world.grid
        pts = g.voxel_to_world(g.padded_flat_to_voxel(flat_path))
        pts[0] = problem.start_m
        pts[-1] = problem.goal_m
        if len(pts) == 1:
            pts = np.vstack([problem.start_m, problem.goal_m])
        if self.enhanced and self.prune:
            # line-of-sight pruning: the one of path.prune, without the field rule
            keep = prune_indices(problem.world.occupancy, ZERO_FIELD, False, np.ascontiguousarray(pts), 0.0)
            pts = pts[keep]
        return pts


@register("aco")
class ACOPlanner(_ColonyPlanner):
    """Classic Ant System (Dorigo, Maniezzo & Colorni 1996) on the voxel graph.

    Parameters: :attr:`params` (``--help-params``): ants, budget, pheromone and
    heuristic exponents, evaporation, deposit, steps per ant, heuristic form, seed.
    """

    name = "aco"
    enhanced = False
    params = _COLONY_PARAMS


@register("eaco")
class EACOPlanner(_ColonyPlanner):
    """Enhanced ACO: MAX-MIN pheromone, ACS exploitation rule, backtracking, line-of-sight pruning.

    Parameters: those of :class:`ACOPlanner` (evaporation 0.1 by default) and the
    enhancements' (:attr:`params`).
    """

    name = "eaco"
    enhanced = True
    params = _COLONY_PARAMS.extend(
        Param("rho", "float", 0.1, "evaporation rate", lo=0.0, hi=1.0, lo_open=True),
        Param("q0", "float", 0.3, "ACS exploitation probability", lo=0.0, hi=1.0, hi_open=True),
        Param("p_best", "float", 0.05, "MMAS probability that a converged colony rebuilds the best path (tau_min)",
              lo=0.0, hi=1.0, lo_open=True, hi_open=True),
        Param("global_best_period", "int", 5, "every this many iterations the global best deposits", lo=1),
        Param("backtrack", "bool", True, "ants in dead ends step back instead of dying"),
        Param("prune", "bool", True, "line-of-sight pruning of the best paths"),
    )

    def _tau_min(self, tau_max: float, n_decisions: int) -> float:
        """tau_min of Stuetzle & Hoos (2000) with avg = 13 choices (half of the 26 moves)."""
        n = max(int(n_decisions), 1)
        p = self.p_best ** (1.0 / n)
        avg = 13.0
        return tau_max * (1.0 - p) / ((avg - 1.0) * p)
