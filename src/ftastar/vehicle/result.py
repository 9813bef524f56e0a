"""The result of one closed-loop run: time series, and the metrics that judge the flight.

The definitions of the metrics (yaw-rate saturation time, heading oscillation on
settled straight legs, first collision) are documented in ``docs/vehicle.md``
section 5 ("Metrics").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..formatting import json_float

#: |r| at or above this fraction of the yaw-rate limit counts as saturated (within 2 % of the limit).
YAW_SATURATION_FRACTION = 0.98
#: A segment is on a straight leg when the path's curvature, averaged over one lookahead, is below this (1/m).
STRAIGHT_CURVATURE_1_M = 1e-6
#: Time on a straight leg after which the heading counts as settled, s (docs/vehicle.md, section 5).
SETTLE_S = 60.0


def yaw_rate_saturation_time(t: np.ndarray, r: np.ndarray, limit_rad_s: float,
                             mask: np.ndarray | None = None) -> float:
    """Total time (s) with ``|r| >= YAW_SATURATION_FRACTION * limit_rad_s``.

    Parameters
    ----------
    t : ndarray (T,)
        Sample times, s (increasing).
    r : ndarray (T,)
        Yaw rate, rad/s.
    limit_rad_s : float
        The yaw-rate limit (the steady yaw rate at full yaw moment).
    mask : ndarray of bool (T,), optional
        Count only these samples.

    Returns
    -------
    float
        Each sample stands for the interval to the next sample; the last one for none.
    """
    t = np.asarray(t, dtype=np.float64)
    if len(t) < 2:
        return 0.0
    sat = np.abs(np.asarray(r, dtype=np.float64)[:-1]) >= YAW_SATURATION_FRACTION * float(limit_rad_s)
    if mask is not None:
        sat &= np.asarray(mask, dtype=bool)[:-1]
    return float(np.sum(np.diff(t)[sat]))


def settled_straight_mask(t: np.ndarray, segment: np.ndarray, seg_kappa: np.ndarray, seg_chi: np.ndarray,
                          settle_s: float = SETTLE_S) -> tuple[np.ndarray, np.ndarray]:
    """Samples flown on a straight leg at least ``settle_s`` after the leg began.

    A straight leg is a run of consecutive samples whose guidance segment has an
    averaged curvature below :data:`STRAIGHT_CURVATURE_1_M` and one tangent angle.

    Returns
    -------
    (mask, leg) : ndarray of bool (T,), ndarray of int (T,)
        ``leg`` numbers the straight legs (-1 off them); ``mask`` marks the
        settled samples.
    """
    t = np.asarray(t, dtype=np.float64)
    seg = np.asarray(segment, dtype=np.int64)
    if len(t) == 0:
        return np.zeros(0, dtype=bool), np.zeros(0, dtype=np.int64)
    straight = np.abs(np.asarray(seg_kappa)[seg]) < STRAIGHT_CURVATURE_1_M
    chi = np.asarray(seg_chi)[seg]
    new_leg = straight.copy()
    new_leg[1:] &= ~straight[:-1] | (np.abs(np.diff(chi)) > 1e-9)
    leg = np.where(straight, np.cumsum(new_leg) - 1, -1)
    start_idx = np.flatnonzero(new_leg)
    leg_start_t = t[start_idx]
    mask = straight & (t - leg_start_t[np.maximum(leg, 0)] >= settle_s) if len(start_idx) else straight
    return mask, leg


def heading_oscillation_deg(psi: np.ndarray, seg_chi_of_sample: np.ndarray, mask: np.ndarray,
                            leg: np.ndarray) -> float:
    """Largest peak-to-peak heading (deg) on any settled straight leg; NaN if there is none.

    The heading is taken relative to the leg's tangent, wrapped to (-180, 180].
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return math.nan
    err = np.degrees(np.angle(np.exp(1j * (np.asarray(psi)[mask] - np.asarray(seg_chi_of_sample)[mask]))))
    legs = np.asarray(leg)[mask]
    order = np.argsort(legs, kind="stable")
    legs, err = legs[order], err[order]
    cut = np.flatnonzero(np.diff(legs)) + 1
    hi = np.maximum.reduceat(err, np.r_[0, cut])
    lo = np.minimum.reduceat(err, np.r_[0, cut])
    return float(np.max(hi - lo))


def first_collision(t: np.ndarray, position: np.ndarray, clearance_m: np.ndarray) -> tuple[float, np.ndarray | None]:
    """Time (s) and point (3,) of the first sample with clearance < 0, or ``(nan, None)``."""
    bad = np.flatnonzero(np.asarray(clearance_m) < 0.0)
    if len(bad) == 0:
        return math.nan, None
    i = int(bad[0])
    return float(t[i]), np.array(position[i], dtype=np.float64)


@dataclass
class TrackResult:
    """Time series and metrics of one closed-loop run.

    Arrays have one row per recorded sample (every ``record_every`` steps and
    the final step).  ``cross_track_error_m`` is the 3-D distance to the nearest
    point of the whole path polyline; ``progress_m`` the arc length of the
    guidance projection (monotone segment index).  ``reason`` is None when
    the goal was reached, else ``"collision"``, ``"missed goal"``, ``"diverged"``
    or ``"timeout"``.

    In a current ``nu`` is the velocity **relative to the water** (what the
    autopilots hold and the hull's drag sees); :attr:`ground_velocity` adds the
    recorded current.  ``energy_j`` is the electrical energy (hotel load plus
    thrust power over the propulsive efficiency, docs/vehicle.md section 2.1),
    ``thrust_work_j`` the mechanical work ``sum |tau . nu_r| dt``.
    """

    t: np.ndarray
    eta: np.ndarray  # (T, 4): x, y, z, psi
    nu: np.ndarray  # (T, 4): u, v, w, r (through the water in a current)
    tau: np.ndarray  # (T, 4): T_u, T_v, T_w, T_r (saturated, held over the following step)
    cross_track_error_m: np.ndarray
    progress_m: np.ndarray
    reached_goal: bool
    reason: str | None
    time_to_goal_s: float
    max_cross_track_error_m: float
    rms_cross_track_error_m: float
    max_heading_rate_rad_s: float
    energy_j: float
    min_clearance_flown_m: float
    path_length_m: float
    flown_distance_m: float
    lookahead_m: float
    dt: float
    vehicle_name: str = ""
    #: yaw-rate limit the saturation time is measured against (rad/s)
    yaw_rate_limit_rad_s: float = math.nan
    #: total time with |r| within 2 % of the yaw-rate limit (s)
    max_yaw_rate_saturation_s: float = 0.0
    #: largest peak-to-peak heading on a settled straight leg (deg); NaN without one
    heading_oscillation_deg: float = math.nan
    #: (T,) True on samples of settled straight legs
    straight_settled: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    #: (T,) clearance of each sample (m); NaN without a clearance function
    clearance_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: first time (s) and point (3,) with clearance < 0; NaN / None without a collision
    collision_time_s: float = math.nan
    collision_point: np.ndarray | None = None
    #: distance (m) from the goal where the goal plane was crossed (or reached); NaN if never
    goal_miss_m: float = math.nan
    goal_tolerance_m: float = math.nan
    #: mechanical work of the thrusters and the rudder, sum |T_u u + T_v v + T_w w + T_r r| dt (J)
    thrust_work_j: float = math.nan
    #: (T, 3) the current (m/s) at each recorded sample; (0, 3) for a run without a current
    current_m_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: largest |current| over the recorded samples (m/s); 0 without a current
    max_current_m_s: float = 0.0
    #: departure time on the current's clock (s)
    departure_time_s: float = 0.0
    #: whether the integral LOS (crab-angle compensation) was on
    integral_los: bool = False
    extra: dict = field(default_factory=dict)
    #: a flight into a goal region: the after-arrival numbers (:class:`ftastar.vehicle.arrival.ArrivalResult`)
    arrival: Any = None

    @property
    def position(self) -> np.ndarray:
        """(T, 3) recorded positions, m."""
        return self.eta[:, :3]

    @property
    def ground_velocity(self) -> np.ndarray:
        """(T, 3) velocity over ground (m/s): ``R_z(psi) (u, v, w)`` plus the current at each sample."""
        psi = self.eta[:, 3]
        u, v, w = self.nu[:, 0], self.nu[:, 1], self.nu[:, 2]
        c, s = np.cos(psi), np.sin(psi)
        out = np.column_stack([u * c - v * s, u * s + v * c, w])
        if len(self.current_m_s) == len(out):
            out = out + self.current_m_s
        return out

    def to_dict(self) -> dict:
        """JSON-serialisable summary (non-finite numbers become ``None``)."""
        return {
            "reached_goal": bool(self.reached_goal),
            "reason": self.reason,
            "time_to_goal_s": json_float(self.time_to_goal_s),
            "max_cross_track_error_m": json_float(self.max_cross_track_error_m),
            "rms_cross_track_error_m": json_float(self.rms_cross_track_error_m),
            "min_clearance_flown_m": json_float(self.min_clearance_flown_m),
            "collision_time_s": json_float(self.collision_time_s),
            "collision_point": (None if self.collision_point is None
                                else [json_float(c) for c in self.collision_point]),
            "goal_tolerance_m": json_float(self.goal_tolerance_m),
            "goal_miss_m": json_float(self.goal_miss_m),
            "energy_j": json_float(self.energy_j),
            "thrust_work_j": json_float(self.thrust_work_j),
            "max_current_m_s": json_float(self.max_current_m_s),
            "departure_time_s": json_float(self.departure_time_s),
            "integral_los": bool(self.integral_los),
            "max_heading_rate_deg_s": json_float(math.degrees(self.max_heading_rate_rad_s)),
            "max_yaw_rate_saturation_s": json_float(self.max_yaw_rate_saturation_s),
            "heading_oscillation_deg": json_float(self.heading_oscillation_deg),
            "path_length_m": json_float(self.path_length_m),
            "flown_distance_m": json_float(self.flown_distance_m),
            "sim_time_s": json_float(self.t[-1] if len(self.t) else 0.0),
            "lookahead_m": json_float(self.lookahead_m),
            "vehicle": self.vehicle_name,
            **(self.arrival.to_dict() if self.arrival is not None else {}),
        }
