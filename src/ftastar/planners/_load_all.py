"""Importing this module registers every planner."""

from . import (
    aco,  # noqa: F401
    astar,  # noqa: F401
    ft_astar,  # noqa: F401
    improved_ft_astar,  # noqa: F401
    rrt,  # noqa: F401
)
