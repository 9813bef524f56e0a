"""FT-A*: A* whose G and H are weighted by the safety and traction fields (paper §3.2).

Two cost models share the one compiled kernel (:mod:`ftastar.search.kernel`):

``ft-astar`` (paper-faithful, eq. 20-26)
    ``G`` accumulates the safety potential of the nodes on the path,
    ``G(v) = G(u) + w_pot E(v) + w_dist |uv|`` (the paper's eq. 20 is
    ``w_pot = 1, w_dist = 0``), and ``H = alpha(omega) (E(v) + E(goal)) / 2 +
    beta(omega) |v - goal|`` (eq. 23) with the alpha/beta schedule of eq. 24-26.
    With ``w_dist = 0`` G is zero in open water, so the search is greedy there:
    not optimal for any cost (the paper's own limitation 1, §5), but it keeps away
    from obstacles.

``ft-astar-risk`` (beyond the paper)
    Edge cost ``|uv| (1 + lam (E(u) + E(v)) / 2)``, a length weighted by risk,
    with the exact free-space distance as heuristic: admissible and consistent,
    so the path is optimal for its cost (``heuristic_weight`` = epsilon > 1 trades
    optimality, bounded by epsilon, for speed).
"""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np

from ..fields import SafetyFieldParams, WeightSchedule, build_safety_field
from ..search import COST_PAPER, COST_RISK, HEUR_OCTILE, CostModel
from .astar import grid_search
from .base import PlanningProblem, PlanResult
from .registry import register

_FIELD_KEYS = {f for f in SafetyFieldParams.__dataclass_fields__}
_WEIGHT_KEYS = {f for f in WeightSchedule.__dataclass_fields__}


def safety_field_for(problem: PlanningProblem, params: SafetyFieldParams) -> tuple[np.ndarray, dict, float]:
    """The safety field of a problem's world for the vehicle's motion (cached on the world).

    The field is built with amplitude 1; every amplitude is a scale factor of it
    (sum and max are both linear in A), so one field serves all planners and the
    metrics.  Returns (field, stats, build seconds).  The build time is returned
    even when the field comes from the cache, so every planner's total time
    honestly includes the field it needs.
    """
    from dataclasses import replace

    params = replace(params, amplitude=1.0)  # planners scale the unit field themselves
    lim = problem.limits
    key = (params, lim.cruise_speed_m_s, lim.max_accel_m_s2, lim.cruise_thrust_n)
    cache = problem.world.__dict__.setdefault("_field_cache", {})
    if key in cache:
        f, st = cache[key]
        return f, st, st["build_s"]
    cache.clear()  # one field per world at a time: it is 4 bytes a voxel
    # eq. 19 with the planned motion: cruise speed, the vehicle's acceleration capability
    # and the propulsion force that holds cruise speed against drag
    f, st = build_safety_field(problem.world, params, lim.cruise_speed_m_s, lim.max_accel_m_s2, lim.cruise_thrust_n)
    cache[key] = (f, st)
    problem.world._safety_field = f
    return f, st, st["build_s"]


def _split(params: dict, allowed: set, what: str) -> dict:
    bad = set(params) - allowed
    if bad:
        raise ValueError(f"unknown {what} parameter(s) {sorted(bad)}; allowed: {sorted(allowed)}")
    return params


def _field_at(field: np.ndarray, problem: PlanningProblem, p_m) -> float:
    g = problem.world.grid
    return float(field.reshape(-1)[g.padded_flat_index(g.world_to_voxel(np.asarray(p_m)[None]))[0]])


@register("ft-astar")
class FTAStarPlanner:
    """Paper-faithful FT-A* (eq. 20-26).

    Parameters
    ----------
    w_pot : float
        Weight of the node potential in G (eq. 20: 1).
    w_dist : float
        Weight of the step length in G (eq. 20: 0; >0 makes G a path cost again).
    amplitude : float
        Potential at an obstacle surface, A = b / (2 pi sx sy sz) of eq. 18.  The
        paper leaves b free; 10 makes one voxel at an obstacle surface cost as much
        as ten metres of progress towards the goal (docs/decisions.md).
    field : dict
        :class:`~ftastar.fields.SafetyFieldParams` overrides (sigma_m, k_v, ...).
    weights : dict
        :class:`~ftastar.fields.WeightSchedule` overrides (alpha_0, beta_u, ...).
    max_expansions : int, optional
    """

    name = "ft-astar"

    def __init__(self, w_pot: float = 1.0, w_dist: float = 0.0, amplitude: float = 10.0, field: dict | None = None,
                 weights: dict | None = None, max_expansions: int | None = None):
        if w_pot < 0 or w_dist < 0:
            raise ValueError(f"w_pot and w_dist must be >= 0 (got {w_pot}, {w_dist})")
        if not amplitude > 0:
            raise ValueError(f"amplitude must be > 0 (got {amplitude})")
        self.amplitude = float(amplitude)
        self.w_pot = float(w_pot)
        self.w_dist = float(w_dist)
        self.field_params = SafetyFieldParams(**_split(dict(field or {}), _FIELD_KEYS, "field"))
        self.weights = WeightSchedule(**_split(dict(weights or {}), _WEIGHT_KEYS, "weights"))
        self.max_expansions = max_expansions

    def search(self, problem: PlanningProblem, name: str | None = None) -> PlanResult:
        t_call = time.perf_counter()
        field, fstats, f_s = safety_field_for(problem, self.field_params)
        t0 = t_call - (f_s - (time.perf_counter() - t_call))  # charge the field's build time (cached or not)
        d_max = float(np.linalg.norm(problem.goal_m - problem.start_m))
        A = self.amplitude
        w = self.weights
        from dataclasses import replace

        scaled = replace(w, alpha_0=w.alpha_0 * A, alpha_i=w.alpha_i * A)  # alpha multiplies E = A * E_unit
        params = scaled.kernel_params(self.w_pot * A, self.w_dist, d_max, _field_at(field, problem, problem.goal_m))
        cost = CostModel(mode=COST_PAPER, node_cost=field, params=params)
        stats = {"field_build_s": f_s, "sigma_eff_m": fstats["sigma_eff_m"], "field_cutoff_m": fstats["cutoff_m"],
                 "field": asdict(self.field_params), "weights": asdict(self.weights),
                 "w_pot": self.w_pot, "w_dist": self.w_dist, "amplitude": A}
        res = grid_search(problem, cost, name or self.name, self.max_expansions, t_start=t0, stats=stats)
        res.stats["_field"] = field
        return res

    def plan(self, problem: PlanningProblem) -> PlanResult:
        return self.search(problem)


@register("ft-astar-risk")
class FTAStarRiskPlanner:
    """Risk-weighted optimal FT-A*: edge cost ``length * (1 + lam * E)``.

    Parameters
    ----------
    lam : float
        Risk weight lambda (>= 0) on the unit-amplitude field; 0 gives plain A*.
        A metre next to an obstacle surface costs ``1 + lam`` metres.
    heuristic_weight : float
        Weighted-A* epsilon >= 1 (cost at most epsilon times the optimum).
    field : dict
        Safety field overrides.
    max_expansions : int, optional
    """

    name = "ft-astar-risk"

    def __init__(self, lam: float = 4.0, heuristic_weight: float = 1.0, field: dict | None = None,
                 max_expansions: int | None = None):
        if lam < 0:
            raise ValueError(f"lam must be >= 0 (got {lam})")
        if not heuristic_weight >= 1:
            raise ValueError(f"heuristic_weight must be >= 1 (got {heuristic_weight})")
        self.lam = float(lam)
        self.heuristic_weight = float(heuristic_weight)
        self.field_params = SafetyFieldParams(**_split(dict(field or {}), _FIELD_KEYS, "field"))
        self.max_expansions = max_expansions

    def plan(self, problem: PlanningProblem) -> PlanResult:
        t_call = time.perf_counter()
        field, fstats, f_s = safety_field_for(problem, self.field_params)
        t0 = t_call - (f_s - (time.perf_counter() - t_call))
        cost = CostModel(mode=COST_RISK, node_cost=field, params=np.array([self.lam]), heuristic=HEUR_OCTILE,
                         heuristic_weight=self.heuristic_weight)
        stats = {"field_build_s": f_s, "sigma_eff_m": fstats["sigma_eff_m"], "lam": self.lam,
                 "heuristic_weight": self.heuristic_weight, "field": asdict(self.field_params)}
        res = grid_search(problem, cost, self.name, self.max_expansions, t_start=t0, stats=stats)
        res.stats["_field"] = field
        return res
