"""What the sampling and colony planners share: budgets, seeds, endpoint checks, the plan() preamble."""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InputError
from ..world.store import free_voxel_count
from .base import PlanningProblem, PlanResult
from .params import SEED, Configurable, Param

MAX_TIME = Param("max_time_s", "float", 30.0, "wall-clock budget, seconds (null = none)", lo=0.0, lo_open=True,
                 optional=True)


def max_iterations(default: int | None, what: str = "iterations") -> Param:
    """The iteration budget parameter (null = none)."""
    return Param("max_iterations", "int", default, f"budget of {what} (null = none)", lo=1, optional=True)


def budget_spent(it: int, t_start: float, max_iterations: int | None, max_time_s: float | None) -> bool:
    """True once the iteration or the wall-time budget (either may be None) is used up."""
    if max_iterations is not None and it >= max_iterations:
        return True
    return max_time_s is not None and time.perf_counter() - t_start >= max_time_s


def resolve_seed(problem: PlanningProblem, seed: int | None) -> int:
    """The planner's own seed, else the problem's (0 when neither is set)."""
    s = problem.seed if seed is None else seed
    return int(s) if s is not None else 0


def free_fraction(world) -> float:
    """Fraction of the world's voxels that are free in the inflated grid (cached by the world)."""
    if world.caches.free_fraction is None:
        world.caches.free_fraction = free_voxel_count(world.occupancy) / world.grid.n_voxels
    return world.caches.free_fraction


def endpoints_problem(problem: PlanningProblem, name: str, t0: float) -> PlanResult | None:
    """A 'failed' result when the start or goal is not in a free voxel (else None)."""
    w = problem.world
    ok = w.is_free(np.vstack([problem.start_m, problem.goal_m]))
    if ok.all():
        return None
    which = "start" if not ok[0] else "goal"
    p = problem.start_m if which == "start" else problem.goal_m
    return PlanResult(name, "failed", total_time_s=time.perf_counter() - t0,
                      message=f"the {which} {tuple(np.round(p, 3))} is outside the world or in a blocked (inflated) voxel")


def zero_length_result(problem: PlanningProblem, name: str) -> PlanResult | None:
    """A found, zero-length plan when start and goal are the same point (else None).

    Nothing to search: the vehicle is already there.  A normal result, not an error.
    """
    region = problem.goal_region
    if region is not None:
        if not bool(region.contains(problem.start_m)[0]):
            return None
        return PlanResult(name, "found", problem.start_m[None].copy(), message="the start lies inside the goal region",
                          stats={"goal_reached_m": problem.start_m.tolist()})
    if float(np.linalg.norm(problem.goal_m - problem.start_m)) > 0.0:
        return None
    return PlanResult(name, "found", problem.start_m[None].copy(), message="start and goal are the same point")


class BudgetedPlanner(Configurable):
    """A stochastic planner with an iteration and/or time budget and a seed.

    Subclasses declare ``max_iterations``, ``max_time_s`` and ``seed`` among their
    parameters and implement :meth:`solve`; :meth:`plan` checks the endpoints first.
    """

    def check(self) -> None:
        if self.config.get("max_iterations") is None and self.config.get("max_time_s") is None:
            raise InputError("planner.max_iterations", "give max_iterations and/or max_time_s (both are null, so the "
                             "planner would never stop)")

    def plan(self, problem: PlanningProblem) -> PlanResult:
        t0 = time.perf_counter()
        bad = endpoints_problem(problem, self.name, t0)
        if bad is not None:
            return bad
        return zero_length_result(problem, self.name) or self.solve(problem, t0)

    def solve(self, problem: PlanningProblem, t0: float) -> PlanResult:  # pragma: no cover - abstract
        raise NotImplementedError


__all__ = ["MAX_TIME", "SEED", "BudgetedPlanner", "budget_spent", "endpoints_problem", "free_fraction",
           "max_iterations", "resolve_seed", "zero_length_result"]


def flight_profiles(problem: PlanningProblem, turning_radius_m: float | None = None,
                    pitch_limit_deg: float | None = None) -> list[tuple[float, float, float]]:
    """(speed m/s, turning radius m, climb limit rad) to try: cruise first, then the vehicle's slower profiles.

    An override of the turning radius or the climb limit gives that one profile only.
    """
    lim = problem.limits
    rho = turning_radius_m or lim.turning_radius_m
    pitch = math.radians(pitch_limit_deg) if pitch_limit_deg else lim.max_pitch_rad
    out = [(lim.cruise_speed_m_s, rho, pitch)]
    if turning_radius_m is None and pitch_limit_deg is None:
        out += [tuple(p) for p in lim.slow_profiles]
    return out
