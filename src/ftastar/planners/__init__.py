"""Planners, interchangeable behind :class:`~ftastar.planners.base.Planner`."""

from .base import Limits, PlanningProblem, PlanResult, make_planner, planner_names, register

__all__ = ["Limits", "PlanningProblem", "PlanResult", "make_planner", "planner_names", "register"]
