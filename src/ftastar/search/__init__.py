"""Compiled graph search over the voxel grid (one A* kernel, pluggable cost models)."""

from . import dstar_kernel as _dstar_kernel  # noqa: F401  (keys the directory's numba cache on it too)
from .kernel import COST_DISTANCE, COST_PAPER, COST_RISK, COST_TRAVEL, HEUR_EUCLIDEAN, HEUR_OCTILE, HEUR_ZERO
from .space import CostModel, GridSearchSpace, SearchOutcome, space_for

__all__ = [
    "COST_DISTANCE",
    "COST_PAPER",
    "COST_RISK",
    "COST_TRAVEL",
    "HEUR_EUCLIDEAN",
    "HEUR_OCTILE",
    "HEUR_ZERO",
    "CostModel",
    "GridSearchSpace",
    "SearchOutcome",
    "space_for",
]
