"""Importing this module registers every planner."""

from . import astar  # noqa: F401
