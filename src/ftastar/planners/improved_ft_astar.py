"""Improved FT-A* (paper §3.3): FT-A*, then redundant-node removal, then Dubins smoothing."""

from __future__ import annotations

import math
import time

from ..path.prune import prune_waypoints
from ..path.smooth import dubins_smooth
from .base import PlanningProblem, PlanResult
from .ft_astar import FTAStarPlanner, FTAStarRiskPlanner
from .registry import register


@register("improved-ft-astar")
class ImprovedFTAStarPlanner:
    """FT-A* + eq. 27 pruning + 3D Dubins smoothing under the vehicle's limits.

    Parameters
    ----------
    search : {"paper", "risk"}
        Which FT-A* cost model finds the grid path.  If the paper-mode path cannot
        be smoothed (its greedy search can hug walls and wiggle vertically), the
        planner retries once with the risk-weighted search (``fallback``).
    fallback : bool
        Allow that retry (default True); ``stats["search_used"]`` says which ran.
    prune_tol : float
        Tolerance of the potential-profile test of eq. 27 (unit-amplitude field).
    turning_radius_m, pitch_limit_deg : float, optional
        Override the vehicle's derived limits.
    sample_step_m : float
        Spacing of the smoothed samples (metres, <= 0.5).
    dubins_model : {"vana_owen", "airplane"}
        3D Dubins model (see :mod:`ftastar.path.dubins3d`).
    **search_params
        Passed to the FT-A* planner (w_pot, w_dist, amplitude, field, weights, lam, ...).
    """

    name = "improved-ft-astar"

    def __init__(self, search: str = "paper", prune_tol: float = 0.02, turning_radius_m: float | None = None,
                 pitch_limit_deg: float | None = None, sample_step_m: float = 0.5, dubins_model: str = "vana_owen",
                 max_refinements: int = 400, fallback: bool = True, **search_params):
        if search not in ("paper", "risk"):
            raise ValueError(f"search must be 'paper' or 'risk' (got {search!r})")
        if prune_tol < 0:
            raise ValueError(f"prune_tol must be >= 0 (got {prune_tol})")
        if turning_radius_m is not None and not turning_radius_m > 0:
            raise ValueError(f"turning_radius_m must be > 0 (got {turning_radius_m})")
        if pitch_limit_deg is not None and not 0 < pitch_limit_deg < 90:
            raise ValueError(f"pitch_limit_deg must be in (0, 90) (got {pitch_limit_deg})")
        if not 0 < sample_step_m <= 0.5:
            raise ValueError(f"sample_step_m must be in (0, 0.5] (got {sample_step_m})")
        self.search_mode = search
        self.fallback = bool(fallback) and search == "paper" and not search_params
        self.searcher = (FTAStarPlanner if search == "paper" else FTAStarRiskPlanner)(**search_params)
        self.prune_tol = float(prune_tol)
        self.turning_radius_m = turning_radius_m
        self.pitch_limit_deg = pitch_limit_deg
        self.sample_step_m = float(sample_step_m)
        self.dubins_model = dubins_model
        self.max_refinements = int(max_refinements)

    def plan(self, problem: PlanningProblem) -> PlanResult:
        res = self._plan_with(self.searcher, problem, self.search_mode)
        if res.status == "failed" and self.fallback:
            first = res
            res = self._plan_with(FTAStarRiskPlanner(), problem, "risk")
            res.total_time_s += first.total_time_s
            res.search_time_s += first.search_time_s
            res.expanded_nodes += first.expanded_nodes
            res.stats["paper_search_failure"] = first.message
            if res.status == "failed":
                res.message = f"{first.message}; risk-weighted fallback: {res.message}"
        return res

    def _profiles(self, problem: PlanningProblem) -> list[tuple[float, float, float]]:
        """(speed, turning radius, climb limit) to try: cruise first, then the vehicle's slower profiles."""
        lim = problem.limits
        rho = self.turning_radius_m or lim.turning_radius_m
        pitch = math.radians(self.pitch_limit_deg) if self.pitch_limit_deg else lim.max_pitch_rad
        out = [(lim.cruise_speed_m_s, rho, pitch)]
        if self.turning_radius_m is None and self.pitch_limit_deg is None:
            out += [tuple(p) for p in lim.slow_profiles]
        return out

    def _plan_with(self, searcher, problem: PlanningProblem, mode: str) -> PlanResult:
        base = searcher.plan(problem)
        t0 = time.perf_counter() - base.total_time_s
        field = base.stats.pop("_field")
        stats = dict(base.stats)
        stats["search_used"] = mode
        if not base.found:
            return PlanResult(self.name, base.status, expanded_nodes=base.expanded_nodes,
                              search_time_s=base.search_time_s, total_time_s=time.perf_counter() - t0,
                              stats=stats, message=base.message)
        raw = base.waypoints
        t1 = time.perf_counter()
        keep = prune_waypoints(problem.world, raw, field, self.prune_tol)
        pruned = raw[keep]
        t2 = time.perf_counter()
        failures = []
        for speed, rho, pitch in self._profiles(problem):
            sm = dubins_smooth(problem.world, pruned, raw, keep, rho, pitch, self.sample_step_m,
                               self.max_refinements, self.dubins_model)
            if sm.ok:
                break
            failures.append(f"at {speed:.2f} m/s: {sm.message}")
        if not sm.ok:
            sm.message = "; ".join(failures)
        t3 = time.perf_counter()
        stats.update(raw_waypoints=int(len(raw)), pruned_waypoints=int(len(pruned)),
                     final_waypoints=int(len(sm.waypoints)), smoothing_refinements=sm.refinements,
                     waypoint_reduction=1.0 - len(sm.waypoints) / len(raw), prune_s=t2 - t1, smooth_s=t3 - t2,
                     turning_radius_m=rho, pitch_limit_deg=math.degrees(pitch), planned_speed_m_s=speed,
                     slowed_down=speed < problem.limits.cruise_speed_m_s - 1e-9, dubins_cases=sm.piece_cases,
                     smoothed=sm.ok, ft_astar_length_m=base.length_m)
        if not sm.ok:
            return PlanResult(self.name, "failed", sm.waypoints, expanded_nodes=base.expanded_nodes,
                              search_time_s=base.search_time_s, total_time_s=time.perf_counter() - t0,
                              stats=stats, message=f"smoothing failed: {sm.message}")
        stats.update(max_curvature_measured=sm.max_curvature, max_pitch_deg_measured=math.degrees(sm.max_pitch_rad))
        S = sm.samples
        res = PlanResult(self.name, "found", sm.waypoints, samples=S[:, :3], expanded_nodes=base.expanded_nodes,
                         search_time_s=base.search_time_s, total_time_s=time.perf_counter() - t0, stats=stats,
                         headings_rad=S[:, 3], pitch_rad=S[:, 4])
        res.stats["_field"] = field
        return res
