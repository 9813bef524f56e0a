"""Classic voxel A* (paper §3.1): 26-connected, no corner cutting, octile heuristic."""

from __future__ import annotations

import time

import numpy as np

from ..search import HEUR_EUCLIDEAN, HEUR_OCTILE, HEUR_ZERO, CostModel, space_for
from .base import PlanningProblem, PlanResult
from .registry import register

HEURISTICS = {"octile": HEUR_OCTILE, "euclidean": HEUR_EUCLIDEAN, "zero": HEUR_ZERO}


def voxel_path_to_waypoints(problem: PlanningProblem, voxels: np.ndarray) -> np.ndarray:
    """Voxel centres of a grid path, with the exact start and goal as end points.

    The start lies inside the first voxel and the goal inside the last; the
    segment from either to its neighbour's centre stays within the two voxels'
    bounding box, which the move rule already requires to be free.
    """
    pts = problem.world.grid.voxel_to_world(voxels)
    pts[0] = problem.start_m
    pts[-1] = problem.goal_m
    return pts


def grid_search(problem: PlanningProblem, cost: CostModel, name: str, max_expansions=None,
                connectivity: int = 26, t_start: float | None = None, stats: dict | None = None) -> PlanResult:
    """Run the shared kernel for a problem and wrap the outcome as a PlanResult."""
    t_start = time.perf_counter() if t_start is None else t_start
    world = problem.world
    space = space_for(world, connectivity)
    s = world.grid.world_to_voxel(problem.start_m[None])[0]
    g = world.grid.world_to_voxel(problem.goal_m[None])[0]
    out = space.search(s, g, cost, max_expansions=max_expansions)
    stats = dict(stats or {})
    stats.update(grid_cost=out.cost, connectivity=connectivity)
    if out.status != "found":
        msg = "no path: the goal is unreachable from the start" if out.status == "no_path" else "expansion limit reached"
        return PlanResult(name, out.status, expanded_nodes=out.expanded, search_time_s=out.search_time_s,
                          total_time_s=time.perf_counter() - t_start, stats=stats, message=msg)
    wp = voxel_path_to_waypoints(problem, out.voxels)
    return PlanResult(name, "found", wp, expanded_nodes=out.expanded, search_time_s=out.search_time_s,
                      total_time_s=time.perf_counter() - t_start, stats=stats)


@register("astar")
class AStarPlanner:
    """Shortest grid path under the no-corner-cutting move rule.

    Parameters
    ----------
    connectivity : {26, 18, 6}
    heuristic : {"octile", "euclidean", "zero"}
        ``octile`` is the exact obstacle-free grid distance (admissible, consistent);
        ``zero`` turns A* into Dijkstra.
    heuristic_weight : float
        Weighted A* factor (>= 1); the path is at most this factor longer than optimal.
    max_expansions : int, optional
        Give up (status ``"limit"``) after this many expansions.
    """

    name = "astar"

    def __init__(self, connectivity: int = 26, heuristic: str = "octile", heuristic_weight: float = 1.0,
                 max_expansions: int | None = None):
        if connectivity not in (6, 18, 26):
            raise ValueError(f"connectivity must be 6, 18 or 26 (got {connectivity})")
        if heuristic not in HEURISTICS:
            raise ValueError(f"heuristic must be one of {', '.join(HEURISTICS)} (got {heuristic!r})")
        if not heuristic_weight >= 1.0:
            raise ValueError(f"heuristic_weight must be >= 1 (got {heuristic_weight})")
        self.connectivity = connectivity
        self.heuristic = heuristic
        self.heuristic_weight = float(heuristic_weight)
        self.max_expansions = max_expansions

    def plan(self, problem: PlanningProblem) -> PlanResult:
        cost = CostModel(heuristic=HEURISTICS[self.heuristic], heuristic_weight=self.heuristic_weight)
        return grid_search(problem, cost, self.name, self.max_expansions, self.connectivity)
