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
from dataclasses import asdict, fields, replace
from typing import Any

import numpy as np

from ..errors import InputError
from ..fields import SafetyField, SafetyFieldParams, WeightSchedule, safety_field
from ..search import COST_PAPER, COST_RISK, HEUR_OCTILE, CostModel
from .astar import grid_search
from .base import PlanningProblem, PlanResult
from .params import MAX_EXPANSIONS, Configurable, Param, ParamSet
from .registry import register
from .travel import ANY_ANGLE, OBJECTIVE, post_process, travel_cost

#: the safety-field parameters a planner's ``field`` mapping may set (eq. 18-19; the
#: amplitude is the planner's own ``amplitude``, not part of the field)
FIELD_PARAMS = ParamSet(
    Param("sigma_m", "float", SafetyFieldParams.sigma_m, "initial radius of influence sigma of eq. 19, metres",
          lo=0.0, lo_open=True),
    Param("k_v", "float", SafetyFieldParams.k_v, "growth of sigma per unit speed, s/m", lo=0.0),
    Param("k_a", "float", SafetyFieldParams.k_a, "growth per unit acceleration, s^2/m", lo=0.0),
    Param("k_tau", "float", SafetyFieldParams.k_tau, "growth per newton of ||tau + tau_E||, 1/N", lo=0.0),
    Param("form", "str", SafetyFieldParams.form, "surface: Gaussian of the distance to the surface; centre: eq. 18",
          choices=("surface", "centre")),
    Param("combine", "str", SafetyFieldParams.combine, "how obstacles' fields add up", choices=("sum", "max")),
    Param("cutoff", "float", SafetyFieldParams.cutoff, "relative value below which the field is zero",
          lo=0.0, hi=1.0, lo_open=True, hi_open=True),
)

#: the alpha/beta schedule of eq. 24-26 (``weights`` mapping)
WEIGHT_PARAMS = ParamSet(*(
    Param(f.name, "float", f.default, doc, lo=0.0)
    for f, doc in zip(fields(WeightSchedule), (
        "potential weight alpha near the goal / in dense water",
        "potential weight alpha far from the goal",
        "omega where alpha starts to change",
        "omega where alpha reaches alpha_i",
        "distance weight beta near the goal",
        "distance weight beta far from the goal",
        "omega where beta starts to change",
        "omega where beta reaches beta_u",
    ))
))

FIELD = Param("field", "mapping", {}, "safety-field overrides (eq. 18-19)", keys=FIELD_PARAMS)
WEIGHTS = Param("weights", "mapping", {}, "alpha/beta schedule overrides (eq. 25-26)", keys=WEIGHT_PARAMS)
AMPLITUDE = Param("amplitude", "float", 10.0, "potential A at an obstacle surface (eq. 18's b / (2 pi sx sy sz))",
                  lo=0.0, lo_open=True)
W_POT = Param("w_pot", "float", 1.0, "weight of the node potential in G (eq. 20: 1)", lo=0.0)
W_DIST = Param("w_dist", "float", 0.0, "weight of the step length in G, per metre (eq. 20: 0)", lo=0.0)
LAM = Param("lam", "float", 4.0, "risk weight lambda: a metre at an obstacle surface costs 1 + lam metres", lo=0.0)
#: the kinodynamic planners' risk weight (hybrid-ft-astar, ompl-kino:*; docs/decisions.md D20)
KINO_LAM = Param("lam", "float", 1.0, "risk weight lambda of the cost (1 + lam E) ds: a metre at an obstacle surface "
                 "costs 1 + lam metres (ft-astar-risk uses 4; 1 keeps paths short in clutter)", lo=0.0)
RISK_HEURISTIC_WEIGHT = Param("heuristic_weight", "float", 1.0,
                              "weighted-A* epsilon (cost <= epsilon x the risk-weighted optimum)", lo=1.0)


def field_params_from(mapping: dict[str, Any]) -> SafetyFieldParams:
    """SafetyFieldParams from a validated ``field`` mapping (amplitude 1: planners scale it)."""
    return SafetyFieldParams(**FIELD_PARAMS.validate(mapping, "planner.field"))


def problem_field(problem: PlanningProblem, params: SafetyFieldParams) -> SafetyField:
    """The problem's world's unit safety field for the problem's planned motion (cached by the world)."""
    return safety_field(problem.world, params, problem.motion)


def field_stats(f: SafetyField) -> dict[str, Any]:
    """The field numbers every FT planner reports (JSON-able)."""
    return {"field_build_s": f.build_s, "sigma_eff_m": f.sigma_eff_m, "field_cutoff_m": f.cutoff_m,
            "field": {k: v for k, v in asdict(f.params).items() if k != "amplitude"}}


@register("ft-astar")
class FTAStarPlanner(Configurable):
    """Paper-faithful FT-A* (eq. 20-26).

    ``G(v) = G(u) + w_pot A E(v) + w_dist |uv|`` (eq. 20: ``w_pot = 1, w_dist = 0``) and
    ``H = alpha(omega) A (E(v) + E(goal)) / 2 + beta(omega) |v - goal|`` (eq. 23-26),
    E the unit safety field.  ``amplitude`` A = 10 makes one voxel at an obstacle
    surface cost as much as ten metres of progress towards the goal (docs/decisions.md
    D9).  Parameters: :attr:`params` (``--help-params``).
    """

    name = "ft-astar"
    supports_goal_region = True
    params = ParamSet(W_POT, W_DIST, AMPLITUDE, FIELD, WEIGHTS, MAX_EXPANSIONS)

    def check(self) -> None:
        self.field_params = field_params_from(self.field)
        try:
            self.schedule = WeightSchedule(**WEIGHT_PARAMS.validate(self.weights, "planner.weights"))
        except InputError:
            raise
        except ValueError as err:
            raise InputError("planner.weights", str(err)) from None

    def search(self, problem: PlanningProblem, name: str | None = None) -> PlanResult:
        """The grid search alone (the improved FT-A* post-processes its result)."""
        t_call = time.perf_counter()
        f = problem_field(problem, self.field_params)
        t0 = t_call - (f.build_s - (time.perf_counter() - t_call))  # charge the field's build time, cached or not
        d_max = float(np.linalg.norm(problem.goal_m - problem.start_m))
        A = self.amplitude
        w = self.schedule
        scaled = replace(w, alpha_0=w.alpha_0 * A, alpha_i=w.alpha_i * A)  # alpha multiplies E = A * E_unit
        params = scaled.kernel_params(self.w_pot * A, self.w_dist, d_max, float(f.at(problem.world, problem.goal_m)[0]))
        cost = CostModel(mode=COST_PAPER, node_cost=f, params=params)
        stats = field_stats(f) | {"weights": asdict(self.schedule), "w_pot": self.w_pot, "w_dist": self.w_dist,
                                  "amplitude": A}
        return grid_search(problem, cost, name or self.name, self.max_expansions, t_start=t0, stats=stats)

    def plan(self, problem: PlanningProblem) -> PlanResult:
        return self.search(problem)


@register("ft-astar-risk")
class FTAStarRiskPlanner(Configurable):
    """Risk-weighted optimal FT-A*: edge cost ``|uv| (1 + lam (E(u) + E(v)) / 2)``.

    E is the unit safety field; with the exact free-space distance as heuristic the
    search is admissible and consistent, so the path is optimal for its cost
    (``heuristic_weight`` = epsilon > 1 trades that, bounded by epsilon, for speed).
    Parameters: :attr:`params` (``--help-params``).
    """

    name = "ft-astar-risk"
    supports_goal_region = True
    params = ParamSet(LAM, RISK_HEURISTIC_WEIGHT, FIELD, MAX_EXPANSIONS, OBJECTIVE, ANY_ANGLE)

    def check(self) -> None:
        self.field_params = field_params_from(self.field)

    def search(self, problem: PlanningProblem, name: str | None = None) -> PlanResult:
        """The grid search alone (the improved FT-A* post-processes its result)."""
        t_call = time.perf_counter()
        f = problem_field(problem, self.field_params)
        t0 = t_call - (f.build_s - (time.perf_counter() - t_call))
        stats = field_stats(f) | {"lam": self.lam, "heuristic_weight": self.heuristic_weight,
                                  "objective": self.objective}
        if self.objective == "distance":
            cost = CostModel(mode=COST_RISK, node_cost=f, params=np.array([self.lam]), heuristic=HEUR_OCTILE,
                             heuristic_weight=self.heuristic_weight)
            return grid_search(problem, cost, name or self.name, self.max_expansions, t_start=t0, stats=stats)
        # time or energy x (1 + lam E): the same kernel, the travel cost model
        cost, plan, tstats = travel_cost(problem, self.objective, self.lam, f, self.heuristic_weight)
        self.travel_plan = plan
        return grid_search(problem, cost, name or self.name, self.max_expansions, t_start=t0, stats=stats | tstats,
                           travel_plan=plan)

    def plan(self, problem: PlanningProblem) -> PlanResult:
        res = self.search(problem)
        if self.objective != "distance":
            t0 = time.perf_counter() - res.total_time_s
            field = problem_field(problem, self.field_params)
            # the risk weight stays in the pull (no more exposed); vertex relaxation would trade clearance
            res = post_process(problem, res, self.travel_plan, self.any_angle, field=field if self.lam > 0 else None)
            res.total_time_s = time.perf_counter() - t0
        return res
