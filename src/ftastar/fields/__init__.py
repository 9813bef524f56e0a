"""Potential fields of FT-A*: the safety field around obstacles (eq. 18-19), the
traction field towards the goal (eq. 15-17) and the alpha/beta weight schedule (eq. 24-26)."""

from .safety import SafetyFieldParams, build_safety_field, dynamic_sigma
from .traction import traction_potential
from .weights import WeightSchedule

__all__ = ["SafetyFieldParams", "WeightSchedule", "build_safety_field", "dynamic_sigma", "traction_potential"]
