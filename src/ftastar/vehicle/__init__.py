"""The AUV: 4-DOF dynamics (Xu et al. 2024, eq. 8), turning limits and closed-loop tracking.

World frame x, y horizontal, z up; heading psi from +x counter-clockwise; heave
w positive up.  See ``docs/vehicle.md``.
"""

from .guidance import PID, ControllerGains, los_course, wrap_to_pi
from .model import AUV4DOF, KNOT_M_S, SteadyTurn, VehicleLimits
from .px210 import px210
from .registry import VEHICLES, make_vehicle, vehicle_from_config
from .simulate import (
    TrackResult,
    fit_circle,
    polyline_distance,
    simulate_open_loop,
    simulate_tracking,
    turning_circle,
)

__all__ = [
    "AUV4DOF",
    "KNOT_M_S",
    "PID",
    "VEHICLES",
    "ControllerGains",
    "SteadyTurn",
    "TrackResult",
    "VehicleLimits",
    "fit_circle",
    "los_course",
    "make_vehicle",
    "polyline_distance",
    "px210",
    "simulate_open_loop",
    "simulate_tracking",
    "turning_circle",
    "vehicle_from_config",
    "wrap_to_pi",
]
