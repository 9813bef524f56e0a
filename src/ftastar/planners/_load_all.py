"""Importing this module registers every planner."""

from . import astar  # noqa: F401
from . import ft_astar  # noqa: F401
from . import improved_ft_astar  # noqa: F401
from . import rrt  # noqa: F401
from . import aco  # noqa: F401
