"""Planners, interchangeable behind :class:`~ftastar.planners.base.Planner`."""

from .base import Limits, Planner, PlanningProblem, PlanResult
from .registry import is_stochastic, make_planner, planner_names, register

__all__ = ["Limits", "PlanResult", "Planner", "PlanningProblem", "is_stochastic", "make_planner", "planner_names", "register"]
