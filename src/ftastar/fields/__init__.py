"""Potential fields of FT-A*: the safety field around obstacles (eq. 18-19), the
traction field towards the goal (eq. 15-17) and the alpha/beta weight schedule (eq. 24-26)."""

from .safety import Motion, SafetyField, SafetyFieldParams, build_safety_field, dynamic_sigma, safety_at_points, safety_field
from .traction import traction_potential
from .weights import WeightSchedule

__all__ = [
    "Motion",
    "SafetyField",
    "SafetyFieldParams",
    "WeightSchedule",
    "build_safety_field",
    "dynamic_sigma",
    "safety_at_points",
    "safety_field",
    "traction_potential",
]
