"""RRT and RRT* in continuous 3D over the world box (paper §4 baselines).

Both planners grow a tree from the start by uniform sampling of the world box
(with goal bias), steering from the nearest tree vertex by at most ``step_m``,
and accepting the new edge only if the compiled exact voxel traversal
(:func:`ftastar.world.validity.segment_free`) finds it free in the *inflated*
occupancy ``world.blocked`` -- the same collision model every other planner
sees.

* **RRT** (LaValle 1998) stops at the first vertex that connects to the goal
  (within ``step_m`` and a free segment).
* **RRT*** (Karaman & Frazzoli 2011) chooses, for each new vertex, the cheapest
  collision-free parent among the vertices within the radius

      r(n) = min(gamma * (log n / n)^(1/3),  radius_cap_factor * step_m)

  and rewires those neighbours through the new vertex when that shortens their
  cost-to-come (propagating the change down their subtrees).  ``gamma`` is
  ``rewire_factor`` times the lower bound of Karaman & Frazzoli (2011, Thm. 38),

      gamma* = 2 (1 + 1/d)^(1/d) (mu(X_free) / zeta_d)^(1/d),  d = 3, zeta_3 = 4 pi / 3,

  with ``mu(X_free)`` the free volume (free voxel fraction x box volume).  It
  keeps improving after the first solution until the budget ends.

Neighbour queries use a uniform bucket grid (cell size ~ ``step_m``) over a
preallocated vertex array, all inside numba: nearest-vertex queries search
cubic shells of cells outwards and fall back to a brute-force scan of all
vertices when that would touch more cells than there are vertices (early,
sparse trees); radius queries scan the cells overlapping the ball.

Reproducibility: every iteration consumes exactly four uniforms drawn from
``numpy.random.default_rng(seed)``, so with an iteration budget the result is
identical for the same seed on any machine.  A time budget (``max_time_s``)
makes the number of iterations -- and hence the result -- depend on the
machine's speed and load.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numba import njit

from ..numba_cache import key_cache_on_sources
from ..world.validity import Occupancy
from ..world.validity import segment_free as _segment_free
from .base import PlanningProblem, PlanResult
from .common import MAX_TIME, SEED, BudgetedPlanner, budget_spent, free_fraction, max_iterations, resolve_seed
from .params import Param, ParamSet
from .registry import register

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("aco.py", "ompl_bridge.py", "ompl_common.py", "rrt.py", "../world/validity.py"))

_CHUNK = 512  # iterations per compiled call between budget checks
_ZETA3 = 4.0 * math.pi / 3.0
_BUCKET_FILL = 4  # refine the neighbour grid when vertices per cell exceed this


# ------------------------------------------------------------------ validation helpers
# ------------------------------------------------------------------ compiled core
@njit(cache=True, inline="always")
def _clamp_cell(v, lo, h, n):
    c = int(np.floor((v - lo) / h))
    if c < 0:
        return 0
    if c >= n:
        return n - 1
    return c


@njit(cache=True, inline="always")
def _d2(nodes, i, q):
    a = nodes[i, 0] - q[0]
    b = nodes[i, 1] - q[1]
    c = nodes[i, 2] - q[2]
    return a * a + b * b + c * c


@njit(cache=True)
def _nearest(nodes, n, q, head, nxt, lo, h, dims):
    """Index of the vertex nearest to q: shell search over the bucket grid, brute force if cheaper."""
    best = np.inf
    bi = -1
    if n <= 64:
        for i in range(n):
            d = _d2(nodes, i, q)
            if d < best:
                best = d
                bi = i
        return bi
    ci = _clamp_cell(q[0], lo[0], h, dims[0])
    cj = _clamp_cell(q[1], lo[1], h, dims[1])
    ck = _clamp_cell(q[2], lo[2], h, dims[2])
    maxr = max(dims[0], max(dims[1], dims[2]))
    scanned = 0
    for R in range(maxr + 1):
        for di in range(-R, R + 1):
            i = ci + di
            if i < 0 or i >= dims[0]:
                continue
            for dj in range(-R, R + 1):
                j = cj + dj
                if j < 0 or j >= dims[1]:
                    continue
                face = abs(di) == R or abs(dj) == R
                dk = -R
                while dk <= R:
                    k = ck + dk
                    if 0 <= k < dims[2]:
                        scanned += 1
                        m = head[(i * dims[1] + j) * dims[2] + k]
                        while m >= 0:
                            d = _d2(nodes, m, q)
                            if d < best:
                                best = d
                                bi = m
                            m = nxt[m]
                    if face or R == 0:
                        dk += 1
                    else:
                        dk += 2 * R
        if bi >= 0 and best <= (R * h) * (R * h):
            return bi
        if scanned > n:  # the shells already cost more than a scan of every vertex
            for i in range(n):
                d = _d2(nodes, i, q)
                if d < best:
                    best = d
                    bi = i
            return bi
    return bi


@njit(cache=True)
def _near(nodes, n, q, r, head, nxt, lo, h, dims, out):
    """Vertices within r of q (written to out); returns their count."""
    r2 = r * r
    cnt = 0
    i0 = _clamp_cell(q[0] - r, lo[0], h, dims[0])
    i1 = _clamp_cell(q[0] + r, lo[0], h, dims[0])
    j0 = _clamp_cell(q[1] - r, lo[1], h, dims[1])
    j1 = _clamp_cell(q[1] + r, lo[1], h, dims[1])
    k0 = _clamp_cell(q[2] - r, lo[2], h, dims[2])
    k1 = _clamp_cell(q[2] + r, lo[2], h, dims[2])
    ncell = (i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1)
    if ncell > n:
        for m in range(n):
            if _d2(nodes, m, q) <= r2:
                out[cnt] = m
                cnt += 1
        return cnt
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            for k in range(k0, k1 + 1):
                m = head[(i * dims[1] + j) * dims[2] + k]
                while m >= 0:
                    if _d2(nodes, m, q) <= r2:
                        out[cnt] = m
                        cnt += 1
                    m = nxt[m]
    return cnt


@njit(cache=True)
def _reparent(j, newp, parent, child, sib):
    old = parent[j]
    # unlink j from its old parent's child list
    c = child[old]
    if c == j:
        child[old] = sib[j]
    else:
        while c >= 0:
            if sib[c] == j:
                sib[c] = sib[j]
                break
            c = sib[c]
    parent[j] = newp
    sib[j] = child[newp]
    child[newp] = j


@njit(cache=True)
def _shift_subtree(j, delta, cost, child, sib, stack):
    """Add delta to the cost of every strict descendant of j."""
    top = 0
    c = child[j]
    while c >= 0:
        stack[top] = c
        top += 1
        c = sib[c]
    while top > 0:
        top -= 1
        v = stack[top]
        cost[v] += delta
        c = child[v]
        while c >= 0:
            stack[top] = c
            top += 1
            c = sib[c]


@njit(cache=True)
def _rebuild_buckets(nodes, n, head, nxt, lo, h, dims):
    head[:] = -1
    for k in range(n):
        c = (_clamp_cell(nodes[k, 0], lo[0], h, dims[0]) * dims[1] + _clamp_cell(nodes[k, 1], lo[1], h, dims[1])) \
            * dims[2] + _clamp_cell(nodes[k, 2], lo[2], h, dims[2])
        nxt[k] = head[c]
        head[c] = k


# ist layout
I_N, I_NCAND, I_BEST, I_NHIST, I_FIRST, I_DONE = 0, 1, 2, 3, 4, 5


@njit(cache=True)
def _rrt_chunk(nodes, parent, cost, child, sib, head, nxt, lo, h, dims,
               occ, box_lo, box_size,
               goal, rand, it_base, star, step, goal_bias, gamma, rcap,
               cand, cand_d, ist, best, hist_it, hist_c,
               s_idx, s_d, s_c, s_ok, stack):
    """Run rand.shape[0] iterations.  Returns the number of iterations done."""
    x = np.empty(3)
    xn = np.empty(3)
    for t in range(rand.shape[0]):
        it = it_base + t
        if rand[t, 0] < goal_bias:
            x[0] = goal[0]
            x[1] = goal[1]
            x[2] = goal[2]
        else:
            for a in range(3):
                x[a] = box_lo[a] + rand[t, 1 + a] * box_size[a]
        n = ist[I_N]
        ni = _nearest(nodes, n, x, head, nxt, lo, h, dims)
        d = math.sqrt(_d2(nodes, ni, x))
        if d < 1e-9:
            continue
        if d > step:
            f = step / d
            for a in range(3):
                xn[a] = nodes[ni, a] + (x[a] - nodes[ni, a]) * f
            dn = step
        else:
            for a in range(3):
                xn[a] = x[a]
            dn = d
        if not _segment_free(occ, nodes[ni], xn):
            continue
        p = ni
        cp = cost[ni] + dn
        m = 0
        if star and n > 1:
            r = gamma * (math.log(n) / n) ** (1.0 / 3.0)
            if r > rcap:
                r = rcap
            m = _near(nodes, n, xn, r, head, nxt, lo, h, dims, s_idx)
            for a in range(m):
                j = s_idx[a]
                s_d[a] = math.sqrt(_d2(nodes, j, xn))
                s_c[a] = cost[j] + s_d[a]
                s_ok[a] = 1 if j == ni else -1
            order = np.argsort(s_c[:m])
            for o in order:
                if s_c[o] >= cp:
                    break
                j = s_idx[o]
                ok = _segment_free(occ, nodes[j], xn)
                s_ok[o] = 1 if ok else 0
                if ok:
                    p = j
                    cp = s_c[o]
                    break
        # add the vertex
        k = n
        for a in range(3):
            nodes[k, a] = xn[a]
        parent[k] = p
        cost[k] = cp
        child[k] = -1
        sib[k] = child[p]
        child[p] = k
        cell = (_clamp_cell(xn[0], lo[0], h, dims[0]) * dims[1] + _clamp_cell(xn[1], lo[1], h, dims[1])) * dims[2] \
            + _clamp_cell(xn[2], lo[2], h, dims[2])
        nxt[k] = head[cell]
        head[cell] = k
        ist[I_N] = n + 1
        rewired = False
        for a in range(m):  # rewire (RRT* only; m == 0 for RRT)
            j = s_idx[a]
            if j == p:
                continue
            nc = cp + s_d[a]
            if nc < cost[j] - 1e-9:
                ok = s_ok[a]
                if ok < 0:
                    ok = 1 if _segment_free(occ, xn, nodes[j]) else 0
                if ok == 1:
                    delta = nc - cost[j]
                    _reparent(j, k, parent, child, sib)
                    cost[j] = nc
                    _shift_subtree(j, delta, cost, child, sib, stack)
                    rewired = True
        # goal connection
        dg = math.sqrt((xn[0] - goal[0]) ** 2 + (xn[1] - goal[1]) ** 2 + (xn[2] - goal[2]) ** 2)
        newc = False
        if dg <= step and (dg < 1e-12 or _segment_free(occ, xn, goal)):
            c = ist[I_NCAND]
            cand[c] = k
            cand_d[c] = dg
            ist[I_NCAND] = c + 1
            newc = True
        if newc or (rewired and ist[I_NCAND] > 0):
            bc = np.inf
            bk = -1
            for c in range(ist[I_NCAND]):
                v = cost[cand[c]] + cand_d[c]
                if v < bc:
                    bc = v
                    bk = c
            if bc < best[0] - 1e-12:
                best[0] = bc
                ist[I_BEST] = bk
                hn = ist[I_NHIST]
                if hn < hist_it.shape[0]:
                    hist_it[hn] = it
                    hist_c[hn] = bc
                    ist[I_NHIST] = hn + 1
                if ist[I_FIRST] < 0:
                    ist[I_FIRST] = it
                if not star:
                    ist[I_DONE] = 1
                    return t + 1
    return rand.shape[0]


_WARM = {"done": False}


def _warmup():
    """Compile (or load from cache) the numba kernels outside any time budget."""
    if _WARM["done"]:
        return
    blocked = np.zeros(27, np.uint8)
    blocked[13] = 0
    one = np.ones(3)
    z = np.zeros(3)
    cap = 8
    nodes = np.full((cap, 3), 0.5)
    i64 = lambda: np.zeros(cap, np.int64)  # noqa: E731
    f64 = lambda: np.zeros(cap)  # noqa: E731
    head = np.full(1, -1, np.int64)
    dims = np.ones(3, np.int64)
    nxt = i64()
    warm_occ = Occupancy(np.zeros(1, np.int32), blocked, (1, 1, 1), z, one, (3, 3, 3), (1, 1, 1))
    for star in (False, True):
        _rebuild_buckets(nodes, 1, head, nxt, z, 1.0, dims)
        ist = np.array([1, 0, -1, 0, -1, 0], dtype=np.int64)
        child = np.full(cap, -1, np.int64)
        _rrt_chunk(nodes, np.full(cap, -1, np.int64), f64(), child, np.full(cap, -1, np.int64), head, nxt, z, 1.0, dims,
                   warm_occ, z, one, np.full(3, 0.5), np.full((2, 4), 0.25), 0, star, 0.1, 0.0,
                   1.0, 1.0, i64(), f64(), ist, np.array([np.inf]), i64(), f64(), i64(), f64(), f64(), i64(), i64())
    _WARM["done"] = True


def _grow(a: np.ndarray, n: int) -> Any:
    """``a`` copied into a new array of ``n`` rows (the rest uninitialised)."""
    b = np.empty((n, *a.shape[1:]), dtype=a.dtype)
    b[: len(a)] = a
    return b


def _thin_history(its, costs, times, k=12):
    """A few points of the best-cost history: first, last and log-spaced in between."""
    n = len(its)
    if n <= k:
        sel = range(n)
    else:
        sel = sorted(set(np.unique(np.round(np.geomspace(1, n, k)).astype(int) - 1).tolist()) | {0, n - 1})
    return [{"iteration": int(its[i]), "time_s": round(float(times[i]), 4), "cost_m": round(float(costs[i]), 3)} for i in sel]


class _TreePlanner(BudgetedPlanner):
    star = False
    rewire_factor = 1.1
    radius_cap_factor = 1.0

    def solve(self, problem: PlanningProblem, t0: float) -> PlanResult:
        _warmup()
        w = problem.world
        g = w.grid
        box_lo = g.origin.astype(np.float64)
        box_size = g.size_m.astype(np.float64)
        diag = float(np.linalg.norm(box_size))
        step = self.step_m if self.step_m is not None else 0.1 * diag
        vol_free = free_fraction(w) * float(np.prod(box_size))
        gamma_star = 2.0 * (1.0 + 1.0 / 3.0) ** (1.0 / 3.0) * (vol_free / _ZETA3) ** (1.0 / 3.0)
        gamma = self.rewire_factor * gamma_star
        rcap = self.radius_cap_factor * step
        # bucket grid: cells of ~step, refined (halved) as the tree fills them
        h = max(step, float(box_size.max()) / 64.0)
        h_min = float(box_size.max()) / 128.0
        dims = np.maximum(np.ceil(box_size / h).astype(np.int64), 1)
        head = np.full(int(np.prod(dims)), -1, dtype=np.int64)

        cap = 4096
        nodes = np.empty((cap, 3))
        parent = np.empty(cap, np.int64)
        cost = np.empty(cap)
        child = np.empty(cap, np.int64)
        sib = np.empty(cap, np.int64)
        nxt = np.empty(cap, np.int64)
        cand = np.empty(cap, np.int64)
        cand_d = np.empty(cap)
        hist_it = np.empty(cap, np.int64)
        hist_c = np.empty(cap)
        s_idx = np.empty(cap, np.int64)
        s_d = np.empty(cap)
        s_c = np.empty(cap)
        s_ok = np.empty(cap, np.int64)
        stack = np.empty(cap, np.int64)
        nodes[0] = problem.start_m
        parent[0] = -1
        cost[0] = 0.0
        child[0] = -1
        sib[0] = -1
        c0 = tuple(np.clip(np.floor((problem.start_m - box_lo) / h).astype(np.int64), 0, dims - 1))
        head[(c0[0] * dims[1] + c0[1]) * dims[2] + c0[2]] = 0
        nxt[0] = -1
        ist = np.array([1, 0, -1, 0, -1, 0], dtype=np.int64)
        best = np.array([np.inf])
        goal = problem.goal_m.astype(np.float64)

        seed = resolve_seed(problem, self.seed)
        rng = np.random.default_rng(seed)
        it = 0
        hist_times: list[float] = []
        first_time = None
        t_search = time.perf_counter()
        while True:
            if budget_spent(it, t_search, self.max_iterations, self.max_time_s):
                break
            k = _CHUNK if self.max_iterations is None else min(_CHUNK, self.max_iterations - it)
            n = int(ist[I_N])
            if n + k + 1 > cap:
                cap = max(2 * cap, n + k + 1)
                nodes, parent, cost, child, sib, nxt, cand, cand_d, hist_it, hist_c = (
                    _grow(a, cap) for a in (nodes, parent, cost, child, sib, nxt, cand, cand_d, hist_it, hist_c))
                s_idx, s_d, s_c, s_ok, stack = (_grow(a[:0], cap) for a in (s_idx, s_d, s_c, s_ok, stack))
            if n > _BUCKET_FILL * len(head) and h / 2 >= h_min:
                h /= 2
                dims = np.maximum(np.ceil(box_size / h).astype(np.int64), 1)
                head = np.empty(int(np.prod(dims)), dtype=np.int64)
                _rebuild_buckets(nodes, n, head, nxt, box_lo, h, dims)
            rand = rng.random((k, 4))
            nh0 = int(ist[I_NHIST])
            done = _rrt_chunk(nodes, parent, cost, child, sib, head, nxt, box_lo, h, dims,
                              w.occupancy, box_lo, box_size,
                              goal, rand, it, self.star, step, self.goal_bias, gamma, rcap,
                              cand, cand_d, ist, best, hist_it, hist_c, s_idx, s_d, s_c, s_ok, stack)
            it += int(done)
            now = time.perf_counter() - t_search
            hist_times.extend([now] * (int(ist[I_NHIST]) - nh0))
            if first_time is None and ist[I_FIRST] >= 0:
                first_time = now
            if ist[I_DONE]:
                break
        search_time = time.perf_counter() - t_search
        n = int(ist[I_N])
        nh = int(ist[I_NHIST])
        stats = {
            "iterations": it,
            "step_m": step,
            "goal_bias": self.goal_bias,
            "first_solution_iteration": int(ist[I_FIRST]) if ist[I_FIRST] >= 0 else None,
            "first_solution_time_s": first_time,
            "best_cost_history": _thin_history(hist_it[:nh], hist_c[:nh], hist_times),
            "seed": seed,
        }
        if self.star:
            stats.update(gamma=gamma, rewire_factor=self.rewire_factor, radius_cap_m=rcap,
                         final_radius_m=min(gamma * (math.log(n) / n) ** (1 / 3), rcap) if n > 1 else 0.0)
        if ist[I_BEST] < 0:
            budget = []
            if self.max_iterations is not None:
                budget.append(f"{self.max_iterations} iterations")
            if self.max_time_s is not None:
                budget.append(f"{self.max_time_s:g} s")
            return PlanResult(self.name, "limit", expanded_nodes=n, search_time_s=search_time,
                              total_time_s=time.perf_counter() - t0, stats=stats,
                              message=(f"no path to the goal within the budget ({' / '.join(budget)}; "
                                       f"{it} iterations, {n} vertices)"))
        v = int(cand[ist[I_BEST]])
        chain = []
        while v >= 0:
            chain.append(v)
            v = int(parent[v])
        wp = nodes[chain[::-1]].copy()
        if np.linalg.norm(wp[-1] - goal) > 1e-12:
            wp = np.vstack([wp, goal])
        else:
            wp[-1] = goal
        stats["cost_m"] = float(best[0])
        return PlanResult(self.name, "found", wp, expanded_nodes=n, search_time_s=search_time,
                          total_time_s=time.perf_counter() - t0, stats=stats)


_TREE_PARAMS = ParamSet(
    Param("step_m", "float", None, "steering step (longest edge), metres; null = 10 % of the world box diagonal",
          lo=0.0, lo_open=True, optional=True),
    Param("goal_bias", "float", 0.05, "probability of sampling the goal itself (OMPL: 0.05)", lo=0.0, hi=1.0,
          hi_open=True),
    max_iterations(200_000),
    MAX_TIME,
    SEED,
)


@register("rrt")
class RRTPlanner(_TreePlanner):
    """Rapidly-exploring random tree (LaValle 1998); stops at the first path.

    Parameters: :attr:`params` (``--help-params``): steering step, goal bias, an
    iteration and/or time budget (it stops at whichever comes first), seed.
    """

    name = "rrt"
    star = False
    params = _TREE_PARAMS


@register("rrt-star")
class RRTStarPlanner(_TreePlanner):
    """Asymptotically optimal RRT* (Karaman & Frazzoli 2011) with choose-parent and rewiring.

    RRT* uses all of its budget, improving the path.  The rewiring radius is
    ``rewire_factor`` times the Karaman-Frazzoli bound gamma*, capped at
    ``radius_cap_factor`` steering steps.  Parameters: :attr:`params`.
    """

    name = "rrt-star"
    star = True
    params = _TREE_PARAMS.extend(
        max_iterations(150_000),
        Param("rewire_factor", "float", 1.1, "gamma = rewire_factor x gamma* (OMPL: 1.1)", lo=1.0),
        Param("radius_cap_factor", "float", 1.0, "rewire radius cap, in steering steps", lo=0.0, lo_open=True),
    )
