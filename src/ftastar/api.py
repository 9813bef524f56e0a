"""The public Python API: plan and fly a scenario with plain inputs and typed results.

The shortest use::

    import ftastar
    plan = ftastar.plan("paper-6", planner="improved-ft-astar", amplitude=5)
    print(plan.length_m, plan.waypoints_m)

Everything the CLI does goes through these functions (and :mod:`ftastar.pipeline`
behind them); none of them prints, parses arguments or exits.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .pipeline import Setup, prepare, result_json, run
from .planners.base import PlanResult
from .world.scenario import Scenario, load_scenario, scenario_from_dict

ScenarioLike = Scenario | str | Path | dict


def _setup_of(scenario: ScenarioLike | Setup, seed: int) -> Setup:
    if isinstance(scenario, Setup):
        return scenario
    if isinstance(scenario, dict):
        scenario = scenario_from_dict(scenario)
    return prepare(scenario, seed=seed)


@dataclass
class Plan:
    """A planned path with its metrics and the world it was planned in.

    Attributes
    ----------
    result : PlanResult
        What the planner returned (status, waypoints, dense samples, timings, stats).
    metrics : dict
        Path metrics: length (m), clearance (m), turning and pitch angles (deg), risk.
    setup : Setup
        The scenario, world, vehicle, limits and planning problem.
    """

    result: PlanResult
    metrics: dict
    setup: Setup

    @property
    def found(self) -> bool:
        """True when a path was found."""
        return self.result.found

    @property
    def status(self) -> str:
        """``found``, ``no_path``, ``limit`` or ``failed``."""
        return self.result.status

    @property
    def length_m(self) -> float:
        """Length of the final path, metres (nan without a path)."""
        return float(self.metrics["length_m"]) if self.found else float("nan")

    @property
    def world(self) -> Any:
        """The :class:`~ftastar.world.world.World` the path was planned in."""
        return self.setup.world

    @property
    def waypoints_m(self) -> np.ndarray:
        """(N, 3) waypoints in the world's local frame, metres (x east, y north, z up)."""
        return self.result.waypoints

    @property
    def samples_m(self) -> np.ndarray:
        """(M, 3) the path sampled every <= 0.5 m in the local frame, metres."""
        return np.asarray(self.result.samples)

    @property
    def waypoints_latlon(self) -> np.ndarray | None:
        """(N, 3) waypoints as latitude (deg), longitude (deg), depth (m, positive down), or None.

        Available where the world is geographic (a terrain with a projection or a scenario
        ``datum:``; :func:`ftastar.world.frames.frame_of`).
        """
        from .world.frames import frame_of

        frame = frame_of(self.setup)
        if frame is None or not self.found or len(self.waypoints_m) == 0:
            return None
        lat, lon, depth = frame.to_latlon(self.waypoints_m)
        return np.column_stack([lat, lon, depth])

    def to_dict(self, with_samples: bool = True) -> dict:
        """The JSON object ``ftastar plan --json`` prints."""
        return result_json(self.setup, self.result, self.metrics, with_samples=with_samples)


def plan(scenario: ScenarioLike | Setup, planner: str | None = None, *, seed: int = 0, **params: Any) -> Plan:
    """Plan a scenario.

    Parameters
    ----------
    scenario : str, Path, dict, Scenario or Setup
        A bundled scenario name (``"paper-6"``), a YAML file, a scenario as a dict,
        a loaded :class:`~ftastar.world.scenario.Scenario`, or a prepared Setup (reused
        worlds plan faster: the field and search buffers stay cached).
    planner : str, optional
        Planner name (``ftastar.planners.planner_names()``, or ``ompl:<Name>``); default:
        the scenario's ``planner`` section.
    seed : int
        Seed for stochastic planners.
    **params
        Planner parameters (see ``ftastar.planners.registry.describe_params(name)``).

    Returns
    -------
    Plan
        ``plan.found`` tells whether a path exists; "no path" is a normal result.

    Raises
    ------
    InputError
        For a bad scenario or parameter (the message names the field).
    """
    setup = _setup_of(scenario, seed)
    result, metrics = run(setup, planner, params)
    return Plan(result, metrics, setup)


@dataclass
class Flight:
    """A plan flown on the vehicle model (closed-loop LOS guidance + PID).

    Attributes
    ----------
    plan : Plan
    track : TrackResult or None
        Time series and metrics of the flight (None when there was no path to fly).
    """

    plan: Plan
    track: Any

    @property
    def reached_goal(self) -> bool:
        """True when the vehicle reached the goal."""
        return bool(self.track is not None and self.track.reached_goal)


def track(scenario: ScenarioLike | Setup | Plan, planner: str | None = None, *, seed: int = 0,
          goal_tolerance_m: float = 2.0, **params: Any) -> Flight:
    """Plan a scenario (or take a plan) and fly it on the scenario's vehicle.

    The vehicle flies at the speed the path was planned for (a smoothing planner may
    have slowed down to turn tighter) with the scenario's controller settings
    (``vehicle: {controller: ...}``).  Arrival is judged at the goal plane; a collision
    (flown clearance below 0) is a failure (``flight.track.reason``).

    Parameters
    ----------
    scenario : str, Path, dict, Scenario, Setup or Plan
        As for :func:`plan`; a Plan is flown as it is.
    planner, seed, **params
        As for :func:`plan` (ignored when ``scenario`` is a Plan).
    goal_tolerance_m : float
        Arrival distance, metres.
    """
    from .vehicle.report import check_goal_tolerance, fly_plan

    tol = check_goal_tolerance(goal_tolerance_m, "goal_tolerance_m")
    p = scenario if isinstance(scenario, Plan) else plan(scenario, planner, seed=seed, **params)
    if not p.found:
        return Flight(p, None)
    return Flight(p, fly_plan(p.setup, p.result, tol, option="goal_tolerance_m"))


__all__ = ["Flight", "Plan", "load_scenario", "plan", "scenario_from_dict", "track"]
