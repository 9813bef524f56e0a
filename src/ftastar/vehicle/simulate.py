"""Closed-loop simulation: a planner's path flown by the 4-DOF AUV under LOS + PID, optionally in a current.

:func:`simulate_tracking` is the entry point; the whole loop (guidance,
autopilots, fixed-step RK4 of eq. 8, in a current the relative-velocity form of
docs/vehicle.md section 9) runs inside one numba-compiled kernel.
:func:`turning_circle` and :func:`simulate_open_loop` are the manoeuvres used to
check the model against its analytic limits.

Paths are ``(N, 3)`` arrays of points ``(x, y, z)`` in metres, z up (the
planner's world frame), typically ~0.5 m apart.  Raw grid paths with sharp
corners and vertical steps are accepted.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from ..currents.base import CurrentField, CurrentGrid
from ..errors import InputError
from .guidance import ControllerGains, segment_distance2
from .loop import (
    REASONS,
    STATUS_REACHED,
    as_kernel_grid,
    no_current_grid,
    path_curvature,
    prepare_path,
    track_kernel,
)
from .manoeuvres import fit_circle, simulate_open_loop, turning_circle
from .model import AUV4DOF
from .result import (
    TrackResult,
    first_collision,
    heading_oscillation_deg,
    settled_straight_mask,
    yaw_rate_saturation_time,
)

__all__ = ["TrackResult", "fit_circle", "polyline_distance", "simulate_open_loop", "simulate_tracking",
           "turning_circle"]


@njit(cache=True)
def _polyline_distance_kernel(points, path, out):
    nseg = path.shape[0] - 1
    for i in range(points.shape[0]):
        px = points[i, 0]
        py = points[i, 1]
        pz = points[i, 2]
        best = 1e300
        for j in range(nseg):
            d2, _ = segment_distance2(path, j, px, py, pz)
            if d2 < best:
                best = d2
        out[i] = math.sqrt(best)


@njit(cache=True)
def _candidate_distance_kernel(points, path, cand, out):
    nseg = path.shape[0] - 1
    for i in range(points.shape[0]):
        best = 1e300
        for c in range(cand.shape[1]):
            v = cand[i, c]
            for j in (v - 1, v):
                if 0 <= j < nseg:
                    d2, _ = segment_distance2(path, j, points[i, 0], points[i, 1], points[i, 2])
                    if d2 < best:
                        best = d2
        out[i] = math.sqrt(best)


#: Above this many (points x segments) pairs the distance uses a KD-tree of the path's vertices.
_BRUTE_FORCE_PAIRS = 20_000_000


def polyline_distance(points, path_xyz) -> np.ndarray:
    """3-D distance of each point ``(K, 3)`` to the nearest point of the polyline ``(N, 3)``.

    Exact by brute force for small problems.  For long runs (a 100 km transit has
    10^5 path samples and 10^6 time steps) the path is resampled every <= 0.5 m
    (same polyline) and only the segments next to each point's 8 nearest
    vertices (scipy cKDTree) are measured: exact unless the path folds back so
    that 8 other vertices are nearer, and then off by at most 0.25 m.
    """
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    path = np.ascontiguousarray(np.asarray(path_xyz, dtype=np.float64).reshape(-1, 3))
    out = np.empty(len(pts), dtype=np.float64)
    if len(path) == 1:
        return np.linalg.norm(pts - path[0], axis=1)
    if len(pts) * (len(path) - 1) <= _BRUTE_FORCE_PAIRS:
        _polyline_distance_kernel(pts, path, out)
        return out
    from scipy.spatial import cKDTree

    from ..path.polyline import resample_polyline

    dense = np.ascontiguousarray(resample_polyline(path, 0.5))
    k = min(8, len(dense))
    _, cand = cKDTree(dense).query(pts, k=k)
    cand = np.ascontiguousarray(np.asarray(cand, dtype=np.int64).reshape(len(pts), k))
    _candidate_distance_kernel(pts, dense, cand, out)
    return out



def _initial_state(vehicle: AUV4DOF, path: np.ndarray, seg_chi: np.ndarray, initial_state, initial_speed) -> np.ndarray:
    if initial_state is not None:
        x0 = np.array(initial_state, dtype=np.float64).reshape(-1)
        if x0.shape != (8,) or not np.all(np.isfinite(x0)):
            raise InputError("initial_state", "must be 8 finite numbers [x, y, z, psi, u, v, w, r]")
        return x0
    x0 = np.zeros(8)
    x0[:3] = path[0]
    x0[3] = seg_chi[0]
    x0[4] = vehicle.cruise_speed_m_s if initial_speed is None else float(initial_speed)
    return x0


#: Grid spacing (m) used when :func:`simulate_tracking` samples a :class:`CurrentField` itself ...
CURRENT_GRID_SPACING_M = 2.0
#: ... with at most this many samples along the longest side of the path's box ...
CURRENT_GRID_MAX_SAMPLES = 128
#: ... and at most this many (space x time) samples in all (12 bytes each).
CURRENT_GRID_MAX_POINTS = 2_000_000


def current_grid_for_path(current: CurrentField, path_xyz, horizon_s: float, margin_m: float) -> CurrentGrid:
    """Sample ``current`` on a grid covering the path's bounding box plus ``margin_m`` (metres).

    Spacing :data:`CURRENT_GRID_SPACING_M`, coarsened so that the longest side has at most
    :data:`CURRENT_GRID_MAX_SAMPLES` samples and the grid (times included) at most
    :data:`CURRENT_GRID_MAX_POINTS`; times as :meth:`CurrentField.sample_times` gives for a
    flight of up to ``horizon_s`` seconds.

    Parameters
    ----------
    current : CurrentField
    path_xyz : array_like (N, 3)
        The path, metres.
    horizon_s : float
        The longest flight time the grid must cover, s.
    margin_m : float
        Added on every side of the box, m.

    Returns
    -------
    CurrentGrid
    """
    path = np.asarray(path_xyz, dtype=np.float64).reshape(-1, 3)
    lo = path.min(axis=0) - margin_m
    hi = path.max(axis=0) + margin_m
    n_t = len(current.sample_times(horizon_s))
    spacing = max(CURRENT_GRID_SPACING_M, float(np.max(hi - lo)) / (CURRENT_GRID_MAX_SAMPLES - 1))
    while n_t * np.prod(np.maximum(2, np.ceil((hi - lo) / spacing) + 1)) > CURRENT_GRID_MAX_POINTS:
        spacing *= 1.25
    return current.to_grid(lo, hi, spacing, horizon_s)


def _checked_current(current, path: np.ndarray, horizon_s: float, margin_m: float) -> CurrentGrid | None:
    if current is None:
        return None
    if isinstance(current, CurrentField):
        current = current_grid_for_path(current, path, horizon_s, margin_m)
    if not isinstance(current, CurrentGrid):
        raise InputError("current", f"must be a CurrentGrid (CurrentField.to_grid) or a CurrentField, got "
                                    f"{type(current).__name__}")
    return as_kernel_grid(current)


def simulate_tracking(
    vehicle: AUV4DOF,
    path_xyz,
    *,
    dt: float = 0.05,
    lookahead_m: float | None = None,
    goal_tolerance_m: float = 2.0,
    clearance_fn: Callable[[np.ndarray], np.ndarray] | None = None,
    speed_m_s: float | None = None,
    gains: ControllerGains | None = None,
    time_limit_s: float | None = None,
    divergence_limit_m: float = 25.0,
    initial_state=None,
    initial_speed_m_s: float | None = None,
    record_every: int = 1,
    current: CurrentGrid | CurrentField | None = None,
    t0_s: float = 0.0,
) -> TrackResult:
    """Fly ``path_xyz`` with LOS guidance and PID autopilots; return time series + metrics.

    Parameters
    ----------
    vehicle : AUV4DOF
    path_xyz : array_like (N, 3)
        Path points, metres, z up.
    dt : float
        Fixed RK4 / controller step, s.
    lookahead_m : float, optional
        LOS lookahead Delta; default ``max(2 L, R_min(cruise))``.
    goal_tolerance_m : float
        Reached when, near the end of the path in arc length, the vehicle is
        within this 3-D distance of the last point, or crosses the goal plane
        (through the last point, normal to the last segment) within it.
        Crossing the goal plane farther out ends the run at once with reason
        ``"missed goal"`` (``goal_miss_m`` says by how much).
    clearance_fn : callable, optional
        ``clearance_fn(points (K, 3)) -> (K,)`` distance to obstacle surfaces;
        its minimum over the flown samples is ``min_clearance_flown_m`` (nan
        without it).  A sample with clearance < 0 is a collision: the run
        fails with reason ``"collision"`` (``collision_time_s`` and
        ``collision_point`` give the first such sample); the flight itself is
        not stopped, so the depth of the penetration stays visible.
    speed_m_s : float, optional
        Commanded surge speed; default the vehicle's cruise speed.
    gains : ControllerGains, optional
        Full tuning; overrides ``lookahead_m`` and ``speed_m_s``.
    time_limit_s : float, optional
        Default ``3 * path_length / speed + 60``; exceeding it fails with
        reason ``"timeout"``.
    divergence_limit_m : float
        Distance to the guidance projection beyond which the run fails with
        reason ``"diverged"``.
    initial_state : array_like (8,), optional
        Default: at the first point, heading along the first segment, surge at
        ``initial_speed_m_s`` (default the commanded speed), other velocities 0.
        In a current the velocities are through the water.
    record_every : int
        Record every n-th step (the final step is always recorded).
    current : CurrentGrid or CurrentField, optional
        The water's velocity (m/s, world frame): a grid from :meth:`CurrentField.to_grid`
        (read trilinearly in space, linearly in time), or a field, which is sampled here on the
        path's box plus ``divergence_limit_m`` (:func:`current_grid_for_path`).  The state's
        velocities ``nu`` are then relative to the water and the kinematics add the current
        (docs/vehicle.md section 9); the speed autopilot holds the through-water speed, and the
        integral LOS compensates the crab angle (``ControllerGains.integral_los``).  None: no
        current, the eq. 8 loop of before, bit for bit.
    t0_s : float
        Departure time, s on the current's clock (the current is read at ``t0_s + t``).

    Returns
    -------
    TrackResult
    """
    for name, val in (("dt", dt), ("goal_tolerance_m", goal_tolerance_m), ("divergence_limit_m", divergence_limit_m)):
        if isinstance(val, bool) or not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise InputError(name, f"must be a finite number > 0, got {val!r}")
    if not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InputError("record_every", f"must be an integer >= 1, got {record_every!r}")
    if isinstance(t0_s, bool) or not (isinstance(t0_s, (int, float)) and math.isfinite(t0_s)):
        raise InputError("t0_s", f"must be a finite number of seconds, got {t0_s!r}")
    path, s_cum, seg_chi, seg_gamma = prepare_path(path_xyz)
    if gains is None:
        if speed_m_s is not None and not (0 < speed_m_s <= vehicle.max_speed_m_s * (1 + 1e-9)):
            raise InputError("speed_m_s", f"must be in (0, {vehicle.max_speed_m_s:.4g}] m/s, got {speed_m_s!r}")
        gains = ControllerGains.for_vehicle(vehicle, lookahead_m=lookahead_m, speed_m_s=speed_m_s)
    seg_kappa = path_curvature(s_cum, seg_chi, gains.lookahead_m)
    length = float(s_cum[-1])
    margin = float(divergence_limit_m)
    if time_limit_s is None:
        ground_speed = gains.speed_m_s
        if current is not None:  # the slowest ground speed a head current allows, at least V / 4
            ground_speed = max(gains.speed_m_s - _max_speed(current, path, margin), 0.25 * gains.speed_m_s)
        time_limit_s = 3.0 * length / ground_speed + 60.0
    if not (math.isfinite(time_limit_s) and time_limit_s > 0):
        raise InputError("time_limit_s", f"must be a finite number > 0, got {time_limit_s!r}")
    grid = _checked_current(current, path, float(time_limit_s), margin)
    n_steps = int(math.ceil(time_limit_s / dt))
    x0 = _initial_state(vehicle, path, seg_chi, initial_state, initial_speed_m_s if initial_speed_m_s is not None
                        else gains.speed_m_s)
    t, x, tau, s, seg, cur, status, t_goal, work, energy, miss = track_kernel(
        vehicle.params_array(), gains.as_array(grid is not None), path, s_cum, seg_chi, seg_gamma,
        seg_kappa, x0,
        float(dt), n_steps, float(goal_tolerance_m), float(divergence_limit_m), int(record_every),
        no_current_grid() if grid is None else grid, grid is not None, float(t0_s),
    )
    pos = np.ascontiguousarray(x[:, :3])
    cte = polyline_distance(pos, path)
    if clearance_fn is not None:
        clr = np.asarray(clearance_fn(pos), dtype=np.float64).reshape(-1)
        if clr.shape != (len(pos),):
            raise InputError("clearance_fn", f"must return one distance per point, got shape {clr.shape}")
        min_clear = float(np.min(clr))
    else:
        clr = np.full(len(pos), math.nan)
        min_clear = math.nan
    flown = float(np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1))) if len(pos) > 1 else 0.0
    reached = status == STATUS_REACHED
    reason = REASONS[status]
    t_col, p_col = first_collision(t, pos, clr)
    if p_col is not None:
        reached, reason, t_goal = False, "collision", math.nan
    settled, leg = settled_straight_mask(t, seg, seg_kappa, seg_chi)
    r_lim = gains.yaw_rate_limit_rad_s if gains.yaw_rate_limit_rad_s > 0 else vehicle.max_yaw_rate_rad_s
    return TrackResult(
        t=t,
        eta=np.ascontiguousarray(x[:, :4]),
        nu=np.ascontiguousarray(x[:, 4:]),
        tau=tau,
        cross_track_error_m=cte,
        progress_m=s,
        reached_goal=reached,
        reason=reason,
        time_to_goal_s=float(t_goal),
        max_cross_track_error_m=float(cte.max()),
        rms_cross_track_error_m=float(np.sqrt(np.mean(cte**2))),
        max_heading_rate_rad_s=float(np.max(np.abs(x[:, 7]))),
        energy_j=float(energy),
        min_clearance_flown_m=min_clear,
        path_length_m=length,
        flown_distance_m=flown,
        lookahead_m=gains.lookahead_m,
        dt=float(dt),
        vehicle_name=vehicle.name,
        yaw_rate_limit_rad_s=r_lim,
        max_yaw_rate_saturation_s=yaw_rate_saturation_time(t, x[:, 7], r_lim),
        heading_oscillation_deg=heading_oscillation_deg(x[:, 3], seg_chi[seg], settled, leg),
        straight_settled=settled,
        clearance_m=clr,
        collision_time_s=t_col,
        collision_point=p_col,
        goal_miss_m=float(miss),
        goal_tolerance_m=float(goal_tolerance_m),
        thrust_work_j=float(work),
        current_m_s=cur if grid is not None else np.zeros((0, 3)),
        max_current_m_s=float(np.max(np.linalg.norm(cur, axis=1))) if grid is not None else 0.0,
        departure_time_s=float(t0_s),
        integral_los=gains.uses_integral_los(grid is not None),
    )


def checked_current_grid(current, path: np.ndarray, horizon_s: float, margin_m: float = 25.0) -> CurrentGrid | None:
    """The kernel's current grid for a flight near ``path`` (a field sampled on the path's box), or None."""
    return _checked_current(current, path, float(horizon_s), margin_m)


def _max_speed(current, path: np.ndarray, margin_m: float) -> float:
    """An upper bound of |current| (m/s) near the path: a grid's largest sample (trilinear reads never
    exceed it), a field's :meth:`CurrentField.speed_bound_m_s` over the path's box plus ``margin_m``."""
    if isinstance(current, CurrentField):
        return float(current.speed_bound_m_s(path.min(axis=0) - margin_m, path.max(axis=0) + margin_m))
    v = np.asarray(as_kernel_grid(current).values if isinstance(current, CurrentGrid) else np.zeros((1, 3)),
                   dtype=np.float64)
    return float(np.sqrt((v**2).sum(-1)).max())
