"""Classic voxel A* (paper §3.1): 26-connected, no corner cutting, octile heuristic."""

from __future__ import annotations

import time

import numpy as np

from ..search import HEUR_EUCLIDEAN, HEUR_OCTILE, HEUR_ZERO, CostModel, space_for
from .base import PlanningProblem, PlanResult
from .params import MAX_EXPANSIONS, Configurable, Param, ParamSet
from .registry import register
from .travel import ANY_ANGLE, OBJECTIVE, SpeedPlan, no_path_message, post_process, travel_cost

HEURISTICS = {"octile": HEUR_OCTILE, "euclidean": HEUR_EUCLIDEAN, "zero": HEUR_ZERO}


def voxel_path_to_waypoints(problem: PlanningProblem, voxels: np.ndarray) -> np.ndarray:
    """Voxel centres of a grid path, with the exact start and goal as end points.

    The start lies inside the first voxel and the goal inside the last; the
    segment from either to its neighbour's centre stays within the two voxels'
    bounding box, which the move rule already requires to be free.  With a goal
    region the path ends on the centre of the goal voxel the search reached
    (inside the region).
    """
    pts = problem.world.grid.voxel_to_world(voxels)
    pts[0] = problem.start_m
    if problem.goal_region is None:
        pts[-1] = problem.goal_m
    return pts


def grid_search(problem: PlanningProblem, cost: CostModel, name: str, max_expansions=None,
                connectivity: int = 26, t_start: float | None = None, stats: dict | None = None,
                travel_plan: SpeedPlan | None = None) -> PlanResult:
    """Run the shared kernel for a problem and wrap the outcome as a PlanResult.

    With ``travel_plan`` (a ``COST_TRAVEL`` search) a "no path" says where the current stopped it.
    """
    t_start = time.perf_counter() if t_start is None else t_start
    world = problem.world
    space = space_for(world, connectivity)
    s = world.grid.world_to_voxel(problem.start_m[None])[0]
    g = world.grid.world_to_voxel(problem.goal_m[None])[0]
    goal_set = problem.goal_voxels()
    out = space.search(s, g, cost, max_expansions=max_expansions, goal_set=goal_set)
    stats = dict(stats or {})
    if goal_set is not None:
        stats["goal_voxels"] = goal_set.count
    stats.update(grid_cost=out.cost, connectivity=connectivity, search_blocks=out.blocks_touched,
                 search_state_bytes=out.state_bytes, field_fill_s=out.field_fill_s)
    if travel_plan is not None:
        stats["current_fill_s"] = out.current_fill_s
    if out.status != "found":
        if out.status == "no_path" and travel_plan is not None:
            msg = no_path_message(problem, travel_plan, out.frontier_m)
        elif out.status == "no_path":
            msg = ("no path: the goal is unreachable from the start" if goal_set is None
                   else "no path: no free voxel of the goal region is reachable from the start")
        elif out.limit_reason == "memory":
            budget = world.caches.max_state_bytes or 0
            cap = world.caches.max_memory_bytes
            of_cap = f" of the {cap / 1e6:.0f} MB cap, after building the world" if cap else ""
            msg = (f"memory limit: the search stopped after {out.expanded:,} expansions with "
                   f"{out.state_bytes / 1e6:.1f} MB of search state and field in {out.blocks_touched:,} blocks "
                   f"(search budget {budget / 1e6:.1f} MB{of_cap}; raise --max-memory)")
        else:
            msg = "expansion limit reached"
        return PlanResult(name, out.status, expanded_nodes=out.expanded, search_time_s=out.search_time_s,
                          total_time_s=time.perf_counter() - t_start, stats=stats, message=msg)
    wp = voxel_path_to_waypoints(problem, out.voxels)
    if goal_set is not None:
        stats["goal_reached_m"] = wp[-1].tolist()
    return PlanResult(name, "found", wp, expanded_nodes=out.expanded, search_time_s=out.search_time_s,
                      total_time_s=time.perf_counter() - t_start, stats=stats)


@register("astar")
class AStarPlanner(Configurable):
    """Shortest grid path under the no-corner-cutting move rule (paper §3.1).

    Parameters are declared in :attr:`params` (``ftastar plan --planner astar --help-params``):
    ``connectivity`` (26, 18 or 6), ``heuristic`` (``octile``, the exact obstacle-free
    grid distance, admissible and consistent; ``euclidean``; ``zero`` turns A* into
    Dijkstra), ``heuristic_weight`` (weighted-A* factor; the path is at most this factor
    longer than optimal), ``max_expansions``, ``objective`` (``distance``; ``time`` or
    ``energy`` in the scenario's current, see :mod:`ftastar.planners.travel`) and
    ``any_angle`` (time/energy: objective-keeping string pulling and vertex relaxation).
    """

    name = "astar"
    #: plans to a goal region's cheapest voxel (``PlanningProblem.goal_region``; docs/goal-regions.md)
    supports_goal_region = True
    params = ParamSet(
        Param("connectivity", "int", 26, "moves: 26 (faces, edges, corners), 18 or 6 (faces)", choices=(6, 18, 26)),
        Param("heuristic", "str", "octile", "octile = exact free-space grid distance; zero = Dijkstra",
              choices=tuple(HEURISTICS)),
        Param("heuristic_weight", "float", 1.0, "weighted-A* factor epsilon (cost <= epsilon x optimal)", lo=1.0),
        MAX_EXPANSIONS,
        OBJECTIVE,
        ANY_ANGLE,
    )

    def plan(self, problem: PlanningProblem) -> PlanResult:
        if self.objective == "distance":
            cost = CostModel(heuristic=HEURISTICS[self.heuristic], heuristic_weight=self.heuristic_weight)
            res = grid_search(problem, cost, self.name, self.max_expansions, self.connectivity)
            res.stats["objective"] = "distance"
            return res
        t0 = time.perf_counter()
        cost, plan, stats = travel_cost(problem, self.objective, 0.0, None, self.heuristic_weight, self.connectivity)
        cost.heuristic = HEURISTICS[self.heuristic]
        res = grid_search(problem, cost, self.name, self.max_expansions, self.connectivity, t_start=t0, stats=stats,
                          travel_plan=plan)
        res = post_process(problem, res, plan, self.any_angle)
        res.total_time_s = time.perf_counter() - t0
        return res
