"""Improved FT-A* (paper §3.3): FT-A*, then redundant-node removal, then Dubins smoothing."""

from __future__ import annotations

import math
import time

from ..currents.travel import path_travel
from ..errors import InputError
from ..formatting import fmt_point
from ..path.current_turns import water_frame_turns
from ..path.objective import pull_taut
from ..path.prune import prune_waypoints
from ..path.smooth import dubins_smooth
from .base import PlanningProblem, PlanResult
from .common import flight_profiles, zero_length_result
from .ft_astar import (
    AMPLITUDE,
    FIELD,
    KINO_LAM,
    LAM,
    RISK_HEURISTIC_WEIGHT,
    W_DIST,
    W_POT,
    WEIGHTS,
    FTAStarPlanner,
    FTAStarRiskPlanner,
    problem_field,
)
from .hybrid_ft_astar import HybridFTAStarPlanner
from .params import MAX_EXPANSIONS, Configurable, Param, ParamSet
from .registry import register
from .travel import OBJECTIVE, flown_travel, problem_current, speed_plan, travel_step_m

#: search parameters that only the paper-mode search uses / only the risk-weighted search uses
_PAPER_ONLY = ("w_pot", "w_dist", "amplitude", "weights")
_RISK_ONLY = ("lam", "heuristic_weight")


@register("improved-ft-astar")
class ImprovedFTAStarPlanner(Configurable):
    """FT-A* + eq. 27 pruning + 3D Dubins smoothing under the vehicle's limits (paper §3.3).

    The grid path comes from the paper-mode FT-A* (``search: paper``, eq. 20-26) or the
    risk-weighted one (``search: risk``); their parameters (``w_pot``, ``w_dist``,
    ``amplitude``, ``weights`` / ``lam``, ``heuristic_weight``; ``field`` and
    ``max_expansions`` for both) are this planner's own.  When the paper-mode path
    cannot be smoothed (its greedy search can hug walls and wiggle vertically), the
    planner retries once with the risk-weighted search if ``fallback`` is on, and when
    that cannot be smoothed either, plans with the kinodynamic ``hybrid-ft-astar``
    (``kinodynamic_fallback``); ``stats["search_used"]`` says which ran.  A parameter that the configured
    searches would not use is refused rather than ignored.  ``objective: time | energy``
    searches with the risk-weighted travel cost, time (or energy) x (1 + lam E) in the
    scenario's current (the paper's eq. 20 has no time form), and replaces eq. 27's pruning by
    string pulling that raises neither the objective nor the exposure
    (:func:`ftastar.path.objective.pull_taut`); the kinodynamic fallback stays current-blind.
    Parameters: :attr:`params` (``--help-params``).
    """

    name = "improved-ft-astar"
    #: the grid search ends on the region's cheapest voxel; pruning and smoothing end there, heading free
    supports_goal_region = True
    params = ParamSet(
        Param("search", "str", "paper", "grid search: paper (FT-A*, eq. 20-26) or risk (risk-weighted, optimal)",
              choices=("paper", "risk")),
        Param("fallback", "bool", True, "retry with the risk-weighted search when the paper path cannot be smoothed"),
        Param("prune_tol", "float", 0.02, "tolerance of eq. 27's potential-profile test (unit field)", lo=0.0),
        Param("turning_radius_m", "float", None, "override the vehicle's turning radius, metres (null = vehicle's)",
              lo=0.0, lo_open=True, optional=True),
        Param("pitch_limit_deg", "float", None, "override the vehicle's climb limit, degrees (null = vehicle's)",
              lo=0.0, hi=90.0, lo_open=True, hi_open=True, optional=True),
        Param("sample_step_m", "float", 0.5, "spacing of the smoothed samples, metres", lo=0.0, hi=0.5, lo_open=True),
        Param("dubins_model", "str", "vana_owen", "3D Dubins model (path/dubins3d)", choices=("vana_owen", "airplane")),
        Param("max_refinements", "int", 400, "waypoints the smoother may insert before giving up", lo=0),
        Param("kinodynamic_fallback", "bool", True, "when no grid path can be smoothed, plan with hybrid-ft-astar "
              "(same field, kinodynamic_lam) before reporting failure"),
        Param("kinodynamic_max_time_s", "float", 30.0, "time budget of that fallback, seconds", lo=0.0, lo_open=True),
        Param("kinodynamic_lam", "float", KINO_LAM.default, "risk weight lambda of that fallback "
              "(hybrid-ft-astar's own default, D20; the grid search's lam is the risk search's)", lo=0.0),
        W_POT, W_DIST, AMPLITUDE, WEIGHTS, LAM, RISK_HEURISTIC_WEIGHT, FIELD, MAX_EXPANSIONS, OBJECTIVE,
    )

    def check(self) -> None:
        if self.objective != "distance" and "search" in self.given and self.search == "paper":
            raise InputError("planner.search", f"'paper' (eq. 20) has no {self.objective} form; use search: risk "
                             "or objective: distance")
        mode = "risk" if self.objective != "distance" else str(self.search)
        unused = _PAPER_ONLY if mode == "risk" else (() if self.fallback else _RISK_ONLY)
        bad = sorted(set(self.given) & set(unused))
        if bad:
            why = ("search is 'risk'" if mode == "risk"
                   else "search is 'paper' and fallback is off (the risk-weighted search never runs)")
            raise InputError(f"planner.{bad[0]}", f"not used when {why}; remove it or change search/fallback")
        kino_only = sorted(set(self.given) & {"kinodynamic_lam", "kinodynamic_max_time_s"})
        if kino_only and not self.kinodynamic_fallback:
            raise InputError(f"planner.{kino_only[0]}", "not used when kinodynamic_fallback is off; remove it or "
                             "turn the fallback on")
        risk = {k: self.config[k] for k in ("lam", "heuristic_weight", "field", "max_expansions", "objective")}
        paper = {k: self.config[k] for k in ("w_pot", "w_dist", "amplitude", "weights", "field", "max_expansions")}
        self.risk_searcher = FTAStarRiskPlanner(**risk)
        self.searcher = FTAStarPlanner(**paper) if mode == "paper" else self.risk_searcher
        self.search_mode = mode
        self.kino = None
        if self.kinodynamic_fallback:
            kino = {"lam": self.kinodynamic_lam, "field": self.field, "max_time_s": self.kinodynamic_max_time_s,
                    "turning_radius_m": self.turning_radius_m, "pitch_limit_deg": self.pitch_limit_deg}
            self.kino = HybridFTAStarPlanner(**{k: v for k, v in kino.items() if v is not None})

    def plan(self, problem: PlanningProblem) -> PlanResult:
        same = zero_length_result(problem, self.name)
        if same is not None:
            return same
        res = self._plan_with(self.searcher, problem, self.search_mode)
        if res.status == "failed" and self.fallback and self.search_mode == "paper":
            first = res
            res = self._plan_with(self.risk_searcher, problem, "risk")
            res.total_time_s += first.total_time_s
            res.search_time_s += first.search_time_s
            res.expanded_nodes += first.expanded_nodes
            res.stats["paper_search_failure"] = first.message
            if res.status == "failed":
                res.message = f"{first.message}; risk-weighted fallback: {res.message}"
        if res.status == "failed" and self.kino is not None:
            first = res
            res = self.kino.plan(problem)
            res.planner = self.name
            res.total_time_s += first.total_time_s
            res.search_time_s += first.search_time_s
            res.expanded_nodes += first.expanded_nodes
            res.stats["search_used"] = "hybrid"
            res.stats["grid_smoothing_failure"] = first.message
            res.stats["objective"] = self.objective  # asked for; the hybrid fallback itself is current-blind
            if self.objective != "distance":
                res.stats["objective_note"] = "kinodynamic fallback: planned current-blind (distance x risk)"
                est = flown_travel(problem, res, self.objective)
                if res.found and not est.feasible:
                    # a time/energy plan that cannot be flown in the current is no answer
                    res.status = "failed"
                    res.message = (f"{first.message}; kinodynamic fallback (hybrid-ft-astar, current-blind): its path "
                                   f"cannot be flown in the current (no way can be made at "
                                   f"{fmt_point(est.blocked_at_m)})")
            if not res.found:
                res.message = f"{first.message}; kinodynamic fallback (hybrid-ft-astar): {res.message}"
        return res

    def _plan_with(self, searcher: FTAStarPlanner | FTAStarRiskPlanner, problem: PlanningProblem,
                   mode: str) -> PlanResult:
        base = searcher.search(problem, self.name)
        t0 = time.perf_counter() - base.total_time_s
        field = problem_field(problem, searcher.field_params)  # the cached field the search used
        stats = dict(base.stats)
        stats["search_used"] = mode
        if not base.found:
            return PlanResult(self.name, base.status, expanded_nodes=base.expanded_nodes,
                              search_time_s=base.search_time_s, total_time_s=time.perf_counter() - t0,
                              stats=stats, message=base.message)
        raw = base.waypoints
        t1 = time.perf_counter()
        if self.objective == "distance":
            keep = prune_waypoints(problem.world, raw, field, self.prune_tol)
        else:
            keep = pull_taut(problem.world, raw, problem_current(problem), speed_plan(problem.limits, self.objective),
                             field=field, step_m=travel_step_m(problem.world))
        pruned = raw[keep]
        t2 = time.perf_counter()
        failures = []
        turns = None
        c_path = 0.0
        if problem.current is not None:
            # the strongest current along the grid path: a ground track of curvature k flown at ground
            # speed g asks for a water-frame heading rate of about g^2 k / V, so the smoother's ground-frame
            # radius is rho (1 + c / V)^2 (then every smoothed track is checked in the water frame)
            c_path = float(path_travel(raw, problem.current, speed_plan(problem.limits, "time"),
                                       step_m=travel_step_m(problem.world)).max_current_m_s)
        for speed, rho, pitch in flight_profiles(problem, self.turning_radius_m, self.pitch_limit_deg):
            # still water: rho itself; in a current, ground radii from rho up to rho (1 + c/V)^2 in turn, the
            # first whose smoothed track the water-frame check accepts wins
            k = 1.0 + c_path / speed
            for rho_ground in dict.fromkeys((rho, rho * k, rho * k * k)):
                sm = dubins_smooth(problem.world, pruned, raw, keep, rho_ground, pitch, self.sample_step_m,
                                   self.max_refinements, self.dubins_model,
                                   start_heading_rad=problem.start_heading_rad,
                                   goal_heading_rad=problem.goal_heading_rad)
                if sm.ok and problem.current is not None:
                    # rho is a water-frame limit: the smoothed ground track must not ask for more in the current
                    turns = water_frame_turns(sm.samples[:, :3], problem.current, speed, rho)
                    if not turns.feasible:
                        sm.ok = False
                        sm.message = (f"in the current the track needs a heading rate of "
                                      f"{turns.max_turn_rate_rad_s:.3f} rad/s at {fmt_point(turns.worst_at_m)}, above "
                                      f"the {turns.allowed_turn_rate_rad_s:.3f} rad/s the vehicle can turn in the water")
                if sm.ok:
                    break
            if sm.ok:
                break
            failures.append(f"at {speed:.2f} m/s: {sm.message}")
        if not sm.ok:
            sm.message = "; ".join(failures)
        t3 = time.perf_counter()
        stats.update(raw_waypoints=int(len(raw)), pruned_waypoints=int(len(pruned)),
                     final_waypoints=int(len(sm.waypoints)), smoothing_refinements=sm.refinements,
                     waypoint_reduction=1.0 - len(sm.waypoints) / len(raw), prune_s=t2 - t1, smooth_s=t3 - t2,
                     turning_radius_m=rho, ground_turning_radius_m=rho_ground, pitch_limit_deg=math.degrees(pitch),
                     planned_speed_m_s=speed,
                     slowed_down=speed < problem.limits.cruise_speed_m_s - 1e-9, dubins_cases=sm.piece_cases,
                     smoothed=sm.ok, ft_astar_length_m=base.length_m)
        if not sm.ok:
            return PlanResult(self.name, "failed", sm.waypoints, expanded_nodes=base.expanded_nodes,
                              search_time_s=base.search_time_s, total_time_s=time.perf_counter() - t0,
                              stats=stats, message=f"smoothing failed: {sm.message}")
        stats.update(max_curvature_measured=sm.max_curvature, max_pitch_deg_measured=math.degrees(sm.max_pitch_rad))
        if turns is not None:
            stats.update(turns.to_dict())
        S = sm.samples
        res = PlanResult(self.name, "found", sm.waypoints, samples=S[:, :3], expanded_nodes=base.expanded_nodes,
                         search_time_s=base.search_time_s, total_time_s=time.perf_counter() - t0, stats=stats,
                         headings_rad=S[:, 3], pitch_rad=S[:, 4])
        return res
