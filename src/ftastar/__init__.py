"""ftastar: field-theory-guided A* path planning for autonomous underwater vehicles.

Data flows one way: scenario -> world -> fields -> planner -> path post-processing
-> metrics / simulation -> report.  All quantities are SI (metres, seconds,
radians) unless a name says otherwise (``*_deg``).

The shortest use::

    import ftastar
    plan = ftastar.plan("paper-6", planner="improved-ft-astar")
    print(plan.found, plan.length_m, plan.waypoints_m)

The names below are loaded on first use, so ``import ftastar`` (and the command
line's ``--help``) stays fast.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> module that defines it
_EXPORTS = {
    "plan": "ftastar.api",
    "track": "ftastar.api",
    "Plan": "ftastar.api",
    "Flight": "ftastar.api",
    "load_scenario": "ftastar.world.scenario",
    "scenario_from_dict": "ftastar.world.scenario",
    "Scenario": "ftastar.world.scenario",
    "prepare": "ftastar.pipeline",
    "Setup": "ftastar.pipeline",
    "make_planner": "ftastar.planners.registry",
    "planner_names": "ftastar.planners.registry",
    "describe_params": "ftastar.planners.registry",
    "register": "ftastar.planners.registry",
    "Planner": "ftastar.planners.base",
    "PlanningProblem": "ftastar.planners.base",
    "PlanResult": "ftastar.planners.base",
    "Limits": "ftastar.planners.base",
    "AStarPlanner": "ftastar.planners.astar",
    "FTAStarPlanner": "ftastar.planners.ft_astar",
    "FTAStarRiskPlanner": "ftastar.planners.ft_astar",
    "ImprovedFTAStarPlanner": "ftastar.planners.improved_ft_astar",
    "RRTPlanner": "ftastar.planners.rrt",
    "RRTStarPlanner": "ftastar.planners.rrt",
    "ACOPlanner": "ftastar.planners.aco",
    "EACOPlanner": "ftastar.planners.aco",
    "AUV4DOF": "ftastar.vehicle",
    "ControllerGains": "ftastar.vehicle",
    "TrackResult": "ftastar.vehicle",
    "make_vehicle": "ftastar.vehicle",
    "px210": "ftastar.vehicle",
    "simulate_tracking": "ftastar.vehicle",
    "InputError": "ftastar.errors",
    "FtastarError": "ftastar.errors",
}

__all__ = [
    "AUV4DOF",
    "ACOPlanner",
    "AStarPlanner",
    "ControllerGains",
    "EACOPlanner",
    "FTAStarPlanner",
    "FTAStarRiskPlanner",
    "Flight",
    "FtastarError",
    "ImprovedFTAStarPlanner",
    "InputError",
    "Limits",
    "Plan",
    "PlanResult",
    "Planner",
    "PlanningProblem",
    "RRTPlanner",
    "RRTStarPlanner",
    "Scenario",
    "Setup",
    "TrackResult",
    "__version__",
    "describe_params",
    "load_scenario",
    "make_planner",
    "make_vehicle",
    "plan",
    "planner_names",
    "prepare",
    "px210",
    "register",
    "scenario_from_dict",
    "simulate_tracking",
    "track",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'ftastar' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from .api import Flight, Plan, plan, track
    from .errors import FtastarError, InputError
    from .pipeline import Setup, prepare
    from .planners.aco import ACOPlanner, EACOPlanner
    from .planners.astar import AStarPlanner
    from .planners.base import Limits, Planner, PlanningProblem, PlanResult
    from .planners.ft_astar import FTAStarPlanner, FTAStarRiskPlanner
    from .planners.improved_ft_astar import ImprovedFTAStarPlanner
    from .planners.registry import describe_params, make_planner, planner_names, register
    from .planners.rrt import RRTPlanner, RRTStarPlanner
    from .vehicle import AUV4DOF, ControllerGains, TrackResult, make_vehicle, px210, simulate_tracking
    from .world.scenario import Scenario, load_scenario, scenario_from_dict
