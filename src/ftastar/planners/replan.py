"""The replanner: from the vehicle's pose to the goal after a map update, incrementally (D* Lite) or from scratch.

:class:`Replanner` keeps one incremental search per mission.  Each :meth:`Replanner.replan`
takes the vehicle's position and heading and, optionally, the
:class:`~ftastar.world.update.MapChange` of the map update since the last call; the grid
path comes from D* Lite (:mod:`ftastar.search.dstar`, ``incremental=True``) or a fresh
A*-kernel search on the same cost (``incremental=False``, the from-scratch comparison), and
then goes through the planner's own post-processing (improved FT-A*: eq. 27 pruning and 3D
Dubins smoothing, the first pose tangent to the vehicle's heading).  The result is checked
against the updated map like a first plan (the smoother's exact traversal of every sample,
then the whole sampled path once more).

Which cost the grid search optimises (``stats["replan_search"]``):

* ``astar``: the step length (``COST_DISTANCE``), any ``heuristic_weight`` ignored (D* Lite
  needs a consistent heuristic; both modes give the optimal path);
* ``ft-astar-risk``: its risk-weighted length (``COST_RISK``, ``lam``, ``field``);
* ``improved-ft-astar``: with ``search: risk`` that cost; with ``search: paper`` and
  ``w_dist > 0`` eq. 20's edge cost ``w_pot A E(v) + w_dist L`` with the consistent
  heuristic ``w_dist x distance`` (eq. 23's is not consistent); with the paper's own
  ``w_dist = 0`` eq. 20 has zero-cost edges in open water, so no consistent heuristic can
  guide an exact search: the planner's own greedy search (eq. 20-26, thousands of
  expansions on paper-10) runs from scratch on the updated map, then its pruning and
  smoothing; its risk-weighted and kinodynamic fallbacks do not run inside a replan (they
  can take seconds); a path that cannot be smoothed is status ``failed`` with the reason.
* any other planner (or an ``objective`` other than distance): planned from scratch with
  its own ``plan``; ``stats["incremental_fallback"]`` says why.

The safety field keeps the first plan's motion (eq. 19's direction of travel), so a replan
reuses the field blocks the update did not reset.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..fields.safety import Motion
from ..search import COST_DISTANCE, COST_PAPER, COST_RISK, CostModel, space_for
from ..search.dstar import DStarLite
from .astar import voxel_path_to_waypoints
from .base import PlanningProblem, PlanResult
from .ft_astar import problem_field
from .registry import make_planner

__all__ = ["Replanner"]


@dataclass
class _FixedMotionProblem(PlanningProblem):
    """A problem from a new start whose eq. 19 motion stays the first plan's (the field is reused)."""

    fixed_motion: Any = None

    @property
    def motion(self) -> Motion:
        """The first plan's motion."""
        return self.fixed_motion


class _GridPath:
    """A searcher stand-in that hands a ready grid path to the improved FT-A*'s post-processing."""

    def __init__(self, result: PlanResult, field_params):
        self.result = result
        self.field_params = field_params

    def search(self, problem: PlanningProblem, name: str | None = None) -> PlanResult:
        return self.result


class Replanner:
    """Replan from the vehicle's pose to the problem's goal after map updates.

    Parameters
    ----------
    setup : pipeline.Setup
        The prepared scenario (world = the vehicle's map, problem, vehicle limits).
    planner : str
        ``improved-ft-astar`` (default), ``astar``, ``ft-astar-risk``; other planners replan
        from scratch with their own ``plan``.
    params : dict, optional
        The planner's parameters (validated as for ``ftastar plan``).
    incremental : bool
        True: D* Lite, repaired after each update; False: a fresh A*-kernel search on the
        same cost every time (the comparison).
    budget_s : float
        Time budget of one replan, seconds: a replan that passes it returns status
        ``limit`` with a message (the search stops at the budget; the incremental search
        keeps its state and continues at the next call).
    """

    def __init__(self, setup, planner: str = "improved-ft-astar", params: dict | None = None,
                 incremental: bool = True, budget_s: float = 1.0):
        self.setup = setup
        self.world = setup.world
        self.problem: PlanningProblem = setup.problem
        self.name = planner
        self.planner: Any = make_planner(planner, **(params or {}))
        self.incremental = bool(incremental)
        self.budget_s = float(budget_s)
        self.motion = self.problem.motion
        self.goal_vox = self.world.grid.world_to_voxel(self.problem.goal_m[None])[0]
        self.cost, self.search_name, self.fallback = self._cost_model()
        self.dstar: DStarLite | None = None

    # ------------------------------------------------------------------ cost
    def _cost_model(self) -> tuple[CostModel | None, str, str]:
        """(cost model, its name, why there is none)."""
        p = self.planner
        objective = getattr(p, "objective", "distance")
        if objective != "distance":
            return None, "", f"objective {objective!r} has time-dependent edges (no incremental form)"
        if self.name == "astar":
            if getattr(p, "connectivity", 26) != 26:
                return None, "", "D* Lite is set up for 26-connectivity here"
            return CostModel(mode=COST_DISTANCE), "distance", ""
        if self.name == "ft-astar-risk":
            return self._risk(p), "risk", ""
        if self.name == "improved-ft-astar":
            if p.search_mode == "risk":
                return self._risk(p.risk_searcher), "risk", ""
            s = p.searcher
            if s.w_dist > 0:
                f = problem_field(self._problem_at(self.problem.start_m, None), s.field_params)
                params = np.zeros(12)
                params[0], params[1] = s.w_pot * s.amplitude, s.w_dist
                return CostModel(mode=COST_PAPER, node_cost=f, params=params), "paper", ""
            return None, "paper", ("eq. 20 with w_dist = 0 has zero-cost edges in open water: no consistent heuristic "
                                   "guides an exact incremental search; the planner's own (greedy) search runs from "
                                   "scratch")
        return None, "", f"planner {self.name!r} has no grid cost D* Lite can run"

    def _risk(self, searcher) -> CostModel:
        f = problem_field(self._problem_at(self.problem.start_m, None), searcher.field_params)
        return CostModel(mode=COST_RISK, node_cost=f, params=np.array([searcher.lam]))

    def _problem_at(self, start_m, heading_rad) -> _FixedMotionProblem:
        base = {f.name: getattr(self.problem, f.name) for f in fields(PlanningProblem)}
        base.update(start_m=np.asarray(start_m, dtype=np.float64), start_heading_rad=heading_rad)
        return _FixedMotionProblem(**base, fixed_motion=self.motion)

    def _astar_cost(self) -> CostModel:
        """The A* kernel's form of the same cost (COST_PAPER: alpha = 0, beta = w_dist: consistent)."""
        assert self.cost is not None
        if self.cost.mode != COST_PAPER:
            return self.cost
        w = self.cost.params
        params = np.array([w[0], w[1], 0.0, 0.0, 0.2, 0.6, w[1], w[1], 0.2, 0.6, 1.0, 0.0])
        return CostModel(mode=COST_PAPER, node_cost=self.cost.node_cost, params=params)

    # ------------------------------------------------------------------ replan
    def replan(self, position_m, heading_rad: float | None, change=None) -> PlanResult:
        """A plan from the vehicle's position (metres) and heading (rad, from +x counter-clockwise) to the goal.

        Parameters
        ----------
        position_m : array_like (3,)
        heading_rad : float or None
            The vehicle's heading; the smoothed path's first pose is tangent to it
            (None: free).
        change : MapChange, optional
            What the map update since the last call changed
            (:func:`ftastar.world.update.apply_map_change`); None when nothing changed.

        Returns
        -------
        PlanResult
            With ``stats`` ``replan_time_s``, ``search_time_s``, ``expansions``,
            ``incremental`` (True when D* Lite ran), ``replan_search`` and, when the
            vehicle's voxel is blocked in the updated map, ``start_moved_m`` (the search
            starts from the nearest free voxel centre).
        """
        t0 = time.perf_counter()
        world = self.world
        pos = np.asarray(position_m, dtype=np.float64).reshape(3)
        stats: dict[str, Any] = {"replan_search": self.search_name}
        start = pos
        if not bool(world.is_free(pos[None])[0]):
            near, dist = world.nearest_free(pos)
            if near is None:
                return self._done(PlanResult(self.name, "no_path", message=(
                    f"no path: the vehicle at {np.round(pos, 1).tolist()} is in blocked water and no free voxel "
                    "is near")), t0, stats, 0, 0.0, False)
            start = near
            stats["start_moved_m"] = float(dist)
            stats["start_note"] = "the vehicle's voxel is blocked in the updated map; planned from the nearest free voxel"
        problem = self._problem_at(start, heading_rad)
        if self.cost is None:
            stats["incremental_fallback"] = self.fallback
            p = self.planner
            res = p._plan_with(p.searcher, problem, "paper") if self.name == "improved-ft-astar" else p.plan(problem)
            return self._done(res, t0, stats, res.expanded_nodes, res.search_time_s, False)
        s_vox = world.grid.world_to_voxel(start[None])[0]
        if self.incremental:
            if self.dstar is None:
                self.dstar = DStarLite(world, self.cost, self.goal_vox, goal_set=problem.goal_voxels())
            elif change is not None:
                stats["updated_vertices"] = self.dstar.update(change, s_vox)
            d = self.dstar.compute(s_vox, deadline_s=t0 + self.budget_s)
            status, voxels, cost, n_exp, t_search = d.status, d.path_vox, d.cost, d.expansions, d.time_s
            reason = d.limit_reason
        else:
            o = space_for(world).search(s_vox, self.goal_vox, self._astar_cost(), goal_set=problem.goal_voxels())
            status, voxels, cost, n_exp, t_search = o.status, o.voxels, o.cost, o.expanded, o.search_time_s
            reason = o.limit_reason
        stats["grid_cost"] = float(cost)
        if status != "found":
            msg = ("no path: the goal is unreachable from the vehicle in the updated map" if status == "no_path"
                   else f"replan stopped ({reason}) after {n_exp:,} expansions")
            return self._done(PlanResult(self.name, status, message=msg), t0, stats, n_exp, t_search,
                              self.incremental)
        base = PlanResult(self.name, "found", voxel_path_to_waypoints(problem, voxels), expanded_nodes=n_exp,
                          search_time_s=t_search, total_time_s=time.perf_counter() - t0,
                          stats={"grid_cost": float(cost)})
        res = self._post(problem, base)
        return self._done(res, t0, stats, n_exp, t_search, self.incremental)

    def _post(self, problem: PlanningProblem, base: PlanResult) -> PlanResult:
        """The planner's own post-processing of a grid path."""
        if self.name != "improved-ft-astar":
            return base
        p = self.planner
        searcher = p.risk_searcher if self.cost is not None and self.cost.mode == COST_RISK else p.searcher
        mode = "risk" if searcher is p.risk_searcher else "paper"
        return p._plan_with(_GridPath(base, searcher.field_params), problem, mode)

    def _done(self, res: PlanResult, t0: float, stats: dict, expansions: int, search_s: float,
              incremental: bool) -> PlanResult:
        samples = res.samples if res.samples is not None else np.empty((0, 3))
        if res.found and len(samples) and not self.world.polyline_free(samples):
            res.status = "failed"
            res.message = "the replanned path touches a blocked voxel of the updated map"
        dt = time.perf_counter() - t0
        res.stats.update(stats)
        res.stats.update(replan_time_s=dt, search_time_s=float(search_s), expansions=int(expansions),
                         incremental=bool(incremental and self.cost is not None))
        res.total_time_s = dt
        if dt > self.budget_s and res.status in ("found", "limit"):
            if res.status == "found":
                res.stats["late_found"] = True  # a path, found after the budget (the caller may still take it)
            res.status = "limit"
            res.message = (f"replan took {dt:.3f} s, over its {self.budget_s:g} s budget"
                           + (f"; {res.message}" if res.message else ""))
        return res

    @staticmethod
    def heading_of(samples_m: np.ndarray) -> float:
        """Horizontal heading (rad) of the first segment of a sampled path."""
        d = np.asarray(samples_m)[1] - np.asarray(samples_m)[0]
        return math.atan2(float(d[1]), float(d[0]))
