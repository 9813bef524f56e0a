"""Planners, interchangeable behind :class:`~ftastar.planners.base.Planner`."""

from .base import Limits, PlanningProblem, PlanResult, make_planner, planner_names, register

__all__ = ["Limits", "PlanResult", "PlanningProblem", "make_planner", "planner_names", "register"]
