"""Arrival in a goal region: enter along the final heading, slow down, stop and hold; the after-arrival metrics.

A plan to a goal region ends on the region's cheapest voxel, at its boundary
(docs/goal-regions.md).  The flown vehicle does not stop there: the plan is flown with
the normal LOS loop to its end, then :func:`arrival_leg` goes straight on along the
vehicle's own direction of travel to a *settle point* inside (the point of that ray,
within ``cap_m``, farthest from the region's boundary, with a free segment to it), and
:func:`hold_kernel` brakes onto it and holds: surge commanded by the along-heading
position error (reverse thrust allowed), the heading held at the vehicle's heading when
the plan ended (no turn after arrival), the depth held by the heave thrusters, sway
held at zero when the vehicle has sway thrust (the PX-210 default has none).  The 4-DOF
model's yaw moment does not depend on speed (eq. 8), so the heading can be held
at rest; the safety field plays no part in flight.

:func:`arrival_metrics` measures, from the first time the vehicle is inside the
region over a hold window: ``arrived_in_region`` (inside at the end and never out
again after entering), ``heading_var_after_arrival_deg2``,
``position_var_after_arrival_m2`` (the trace of the position covariance) and
``time_to_region_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from ..currents.base import grid_velocity
from ..formatting import json_float
from .guidance import G_U_D, G_W_LIM, heading_control, heave_control, speed_control, sway_control
from .model import P_EFF, P_HOTEL, rk4_step, rk4_step_current, saturate_tau

#: the settle point lies at most this far (m) past where the vehicle reached the end of its plan
SETTLE_CAP_M = 6.0
#: and at least this far, when the region is that deep along the final heading (m)
SETTLE_MIN_M = 1.0
#: length of the hold window the after-arrival metrics are measured over (s)
HOLD_WINDOW_S = 30.0
#: the hold runs this much longer than the window (s), for a vehicle that enters the region only after the plan ended
ENTRY_ALLOWANCE_S = 60.0
#: time step (s) of a hold that is the whole flight (a start inside the region; simulate_tracking's default)
HOLD_DT_S = 0.05
#: position gain of the hold (1/s): commanded surge = gain x along-heading error, clipped
HOLD_POSITION_GAIN = 0.15
#: position gain of the depth hold (1/s)
HOLD_DEPTH_GAIN = 0.3


@dataclass(frozen=True)
class ArrivalLeg:
    """The straight leg from where the vehicle reached the end of its plan to the settle point inside the region."""

    points: np.ndarray  # (K, 3) the leg, metres, its origin first
    settle_m: np.ndarray  # (3,) the settle point
    heading_rad: float  # the leg's heading (from +x, counter-clockwise)
    depth_inside_m: float  # distance of the settle point from the region's boundary


def final_direction(path_xyz: np.ndarray, back_m: float) -> np.ndarray:
    """Unit direction of the path's last ``back_m`` of arc length (a staircase's mean direction, not its last step)."""
    P = np.asarray(path_xyz, dtype=np.float64).reshape(-1, 3)
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0.0:
        return np.array([1.0, 0.0, 0.0])
    target = max(s[-1] - back_m, 0.0)
    start = np.array([np.interp(target, s, P[:, a]) for a in range(3)])
    d = P[-1] - start
    n = float(np.linalg.norm(d))
    return d / n if n > 0 else (P[-1] - P[-2]) / max(float(seg[-1]), 1e-12)


def arrival_leg(region: Any, world: Any, origin_m, direction, cap_m: float = SETTLE_CAP_M,
                step_m: float = 0.25) -> ArrivalLeg:
    """The settle point: on the ray from ``origin_m`` along ``direction``, within ``cap_m``, farthest inside ``region``.

    Only the first run of ray points inside the region counts, and only points reached by a free
    segment (``world.segment_free``; None: no check); a point at least :data:`SETTLE_MIN_M` past
    the entry is preferred.  When the ray never enters the region the settle point is ``origin_m``.
    """
    o = np.asarray(origin_m, dtype=np.float64).reshape(3)
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    heading = math.atan2(d[1], d[0])
    ts = np.arange(0.0, cap_m + 1e-9, step_m)
    cand = o + ts[:, None] * d
    inside = np.asarray(region.contains(cand), dtype=bool)
    if not inside.any():
        return ArrivalLeg(o[None].copy(), o.copy(), float(heading), 0.0)
    a = int(np.argmax(inside))
    b = a + (int(np.argmin(inside[a:])) if not inside[a:].all() else len(ts) - a)  # the first run inside: a..b-1
    depth = np.asarray(region.depth_inside(cand[a:b]), dtype=np.float64)
    far_enough = ts[a:b] >= ts[a] + min(SETTLE_MIN_M, ts[b - 1] - ts[a]) - 1e-9
    best = a
    for i in np.argsort(-np.where(far_enough, depth, -1.0), kind="stable"):
        k = a + int(i)
        if world is None or bool(world.segment_free(o, cand[k])):
            best = k
            break
    return ArrivalLeg(cand[:best + 1].copy(), cand[best].copy(), float(heading), float(depth[best - a]))


def _last_heading(P: np.ndarray) -> float:
    for i in range(len(P) - 1, 0, -1):
        d = P[i] - P[i - 1]
        if math.hypot(d[0], d[1]) > 1e-6:
            return math.atan2(d[1], d[0])
    return 0.0


@njit(cache=True)
def hold_kernel(p, g, x0, target, psi_hold, dt, n_steps, stride, grid, has_current, t0):
    """Hold ``target`` (x, y, z) at heading ``psi_hold`` from state ``x0`` for ``n_steps`` steps.

    Surge: ``u_d = clip(k (target - position) . heading, -u_max/2, u_max)`` with ``u_max`` the
    commanded speed; heave: ``w_d = clip(k_z (z_t - z), +-w_lim)``; heading PID on ``psi_hold``
    with zero rate feed-forward; sway held at zero (no thrust on an under-actuated hull).
    Returns (t, x, tau, current, energy_j): records every ``stride`` steps and the last, the
    first record one step after ``x0``; ``energy_j`` the electrical energy used up to each
    record, as the tracking loop counts it.
    """
    n_rec_max = n_steps // stride + 2
    rec_t = np.empty(n_rec_max)
    rec_x = np.empty((n_rec_max, 8))
    rec_tau = np.empty((n_rec_max, 4))
    rec_c = np.zeros((n_rec_max, 3))
    rec_e = np.zeros(n_rec_max)
    state = x0.copy()
    tau = np.zeros(4)
    tau_s = np.zeros(4)
    work = np.zeros((5, 8))
    i_u = 0.0
    i_v = 0.0
    i_w = 0.0
    i_psi = 0.0
    u_max = g[G_U_D]
    w_lim = g[G_W_LIM]
    cp = math.cos(psi_hold)
    sp = math.sin(psi_hold)
    energy = 0.0
    hotel = p[P_HOTEL]
    eff = p[P_EFF]
    n_rec = 0
    cu = 0.0
    cv = 0.0
    cw = 0.0
    for step in range(1, n_steps + 1):
        px = state[0]
        py = state[1]
        pz = state[2]
        u = state[4]
        v = state[5]
        w = state[6]
        r = state[7]
        t = (step - 1) * dt
        if has_current:
            cu, cv, cw = grid_velocity(grid, px, py, pz, t0 + t)
        e_al = (target[0] - px) * cp + (target[1] - py) * sp
        u_d = min(max(HOLD_POSITION_GAIN * e_al, -0.5 * u_max), u_max)
        w_d = min(max(HOLD_DEPTH_GAIN * (target[2] - pz), -w_lim), w_lim)
        tau[0], i_u = speed_control(p, g, u_d, u, v, r, i_u, dt)
        tau[1], i_v = sway_control(p, g, u, v, r, i_v, dt)
        tau[2], i_w = heave_control(p, g, w_d, w, i_w, dt)
        tau[3], i_psi = heading_control(p, g, state[3], psi_hold, r, 0.0, i_psi, dt)
        saturate_tau(tau, p, tau_s)
        energy += (hotel + (abs(tau_s[0] * u) + abs(tau_s[1] * v) + abs(tau_s[2] * w)) / eff) * dt
        if has_current:
            rk4_step_current(state, tau_s, p, dt, work, grid, t0 + t)
        else:
            rk4_step(state, tau_s, p, dt, work)
        if step % stride == 0 or step == n_steps:
            rec_t[n_rec] = step * dt
            for i in range(8):
                rec_x[n_rec, i] = state[i]
            for i in range(4):
                rec_tau[n_rec, i] = tau_s[i]
            rec_c[n_rec, 0] = cu
            rec_c[n_rec, 1] = cv
            rec_c[n_rec, 2] = cw
            rec_e[n_rec] = energy
            n_rec += 1
    return rec_t[:n_rec], rec_x[:n_rec], rec_tau[:n_rec], rec_c[:n_rec], rec_e[:n_rec]


@dataclass
class ArrivalResult:
    """The after-arrival numbers of a flight into a goal region (SI units; NaN when never inside)."""

    arrived_in_region: bool
    time_to_region_s: float
    heading_var_after_arrival_deg2: float
    position_var_after_arrival_m2: float
    hold_window_s: float
    settle_point_m: np.ndarray
    settle_depth_inside_m: float
    final_distance_to_settle_m: float

    def to_dict(self) -> dict:
        """JSON-able keys of the track JSON."""
        return {
            "arrived_in_region": bool(self.arrived_in_region),
            "time_to_region_s": json_float(self.time_to_region_s),
            "heading_var_after_arrival_deg2": json_float(self.heading_var_after_arrival_deg2),
            "position_var_after_arrival_m2": json_float(self.position_var_after_arrival_m2),
            "hold_window_s": json_float(self.hold_window_s),
            "settle_point_m": [json_float(v) for v in self.settle_point_m],
            "settle_depth_inside_m": json_float(self.settle_depth_inside_m),
            "final_distance_to_settle_m": json_float(self.final_distance_to_settle_m),
        }


def arrival_metrics(region: Any, t, eta, leg: ArrivalLeg, hold_window_s: float = HOLD_WINDOW_S) -> ArrivalResult:
    """After-arrival metrics of a recorded flight (``t`` (T,), ``eta`` (T, 4): x, y, z, psi).

    The window runs from the first sample inside ``region`` for ``hold_window_s`` (or to the
    end of the record).  Heading variance is over the unwrapped heading (deg^2); position
    variance is the sum of the per-axis variances (m^2).
    """
    t = np.asarray(t, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)
    inside = np.asarray(region.contains(eta[:, :3]), dtype=bool)
    final_d = float(np.linalg.norm(eta[-1, :3] - leg.settle_m)) if len(eta) else math.nan
    if not inside.any():
        return ArrivalResult(False, math.nan, math.nan, math.nan, hold_window_s, leg.settle_m,
                             leg.depth_inside_m, final_d)
    i0 = int(np.argmax(inside))
    arrived = bool(inside[i0:].all())
    win = (t >= t[i0]) & (t <= t[i0] + hold_window_s)
    psi = np.degrees(np.unwrap(eta[:, 3]))[win]
    pos = eta[win, :3]
    return ArrivalResult(arrived, float(t[i0]), float(np.var(psi)), float(np.var(pos, axis=0).sum()),
                         hold_window_s, leg.settle_m, leg.depth_inside_m, final_d)


def fly_into_region(vehicle: Any, region: Any, world: Any, samples, gains: Any, *, clearance_fn=None,
                    goal_tolerance_m: float = 2.0, record_every: int = 1, current: Any = None, t0_s: float = 0.0,
                    hold_window_s: float = HOLD_WINDOW_S, initial_heading_rad: float = 0.0) -> Any:
    """Fly a plan that ends on a goal region's boundary into the region, stop at the settle point and hold.

    The approach is :func:`~ftastar.vehicle.simulate.simulate_tracking` on the plan; once it
    reaches the plan's end, the :func:`arrival_leg` runs straight on along the vehicle's own
    direction of travel to the settle point and the :func:`hold_kernel` stops there, holding
    the vehicle's heading of that moment, for ``hold_window_s``.  The returned :class:`TrackResult` holds
    the whole flight (the hold appended to every time series) and ``arrival``
    (:class:`ArrivalResult`); ``reached_goal`` also needs ``arrived_in_region``, else the
    reason is ``"left the goal region"``.

    Parameters
    ----------
    vehicle : AUV4DOF
    region : GoalRegion
    world : World or None
        For the free-segment check of the arrival leg (None: no check).
    samples : array_like (N, 3)
        The planned path, metres.
    gains : ControllerGains
    clearance_fn, goal_tolerance_m, record_every, current, t0_s
        As :func:`~ftastar.vehicle.simulate.simulate_tracking`.
    hold_window_s : float
        Hold duration and metric window, s.
    initial_heading_rad : float
        Heading of a vehicle that starts inside the region (a zero-length plan): it holds
        its position at rest, s and heading, from t = 0.

    Returns
    -------
    TrackResult
    """
    from dataclasses import replace

    from .result import first_collision
    from .simulate import checked_current_grid, polyline_distance, simulate_tracking

    P = np.asarray(samples, dtype=np.float64).reshape(-1, 3)
    path = P
    if len(P) and bool(np.all(P[0] == P)) and bool(region.contains(P[0])[0]):
        return _hold_in_place(vehicle, region, P[0], gains, clearance_fn, record_every, current, t0_s,
                              hold_window_s, initial_heading_rad)
    tr = simulate_tracking(vehicle, P, gains=gains, goal_tolerance_m=goal_tolerance_m, clearance_fn=clearance_fn,
                           record_every=record_every, current=current, t0_s=t0_s)
    # straight on from where the vehicle reached the end of the plan, along its own direction of travel
    here = tr.eta[-1, :3]
    vel = tr.ground_velocity[-1]
    direction = vel if float(np.linalg.norm(vel)) > 0.05 else final_direction(P, gains.lookahead_m)
    leg = arrival_leg(region, world, here, direction)
    if not tr.reached_goal and tr.reason == "missed goal" and bool(region.contains(leg.settle_m)[0]):
        # past the plan's end outside the point tolerance, but heading into the region: the region is the goal
        tr = replace(tr, reached_goal=True, reason=None, time_to_goal_s=float(tr.t[-1]))
    if tr.reached_goal:
        grid = checked_current_grid(current, path, tr.t[-1] + hold_window_s + ENTRY_ALLOWANCE_S + 60.0)
        x0 = np.concatenate([tr.eta[-1], tr.nu[-1]])
        # the vehicle may reach the plan's end (within the point tolerance) just before the boundary: hold long
        # enough to cover the window after it enters, then keep the window
        n = int(math.ceil((hold_window_s + ENTRY_ALLOWANCE_S) / tr.dt))
        th, xh, tauh, ch, e_hold = hold_kernel(
            vehicle.params_array(), gains.as_array(grid is not None), x0, np.ascontiguousarray(leg.settle_m),
            float(tr.eta[-1, 3]), float(tr.dt), n, int(record_every), grid if grid is not None else _no_grid(),
            grid is not None, float(t0_s) + float(tr.t[-1]))
        seen = np.concatenate([region.contains(tr.eta[:, :3]), region.contains(xh[:, :3])])
        if seen.any():
            t_in = float(np.concatenate([tr.t, tr.t[-1] + th])[int(np.argmax(seen))])
            keep = tr.t[-1] + th <= t_in + hold_window_s + 1e-9
            keep[: max(int(np.count_nonzero(keep)), 1)] = True
            th, xh, tauh, ch, e_hold = th[keep], xh[keep], tauh[keep], ch[keep], e_hold[keep]
        pos = np.ascontiguousarray(xh[:, :3])
        clr = (np.asarray(clearance_fn(pos), dtype=np.float64).reshape(-1) if clearance_fn is not None
               else np.full(len(pos), math.nan))
        t_all = np.concatenate([tr.t, tr.t[-1] + th])
        eta = np.vstack([tr.eta, xh[:, :4]])
        clr_all = np.concatenate([tr.clearance_m, clr])
        cte = np.concatenate([tr.cross_track_error_m, polyline_distance(pos, path)])
        flown = tr.flown_distance_m + float(np.linalg.norm(np.diff(np.vstack([tr.eta[-1:, :3], pos]), axis=0),
                                                           axis=1).sum())
        t_col, p_col = first_collision(t_all, eta[:, :3], clr_all)
        tr = replace(
            tr, t=t_all, eta=eta, nu=np.vstack([tr.nu, xh[:, 4:]]), tau=np.vstack([tr.tau, tauh]),
            cross_track_error_m=cte, progress_m=np.concatenate([tr.progress_m, np.full(len(th), tr.progress_m[-1])]),
            clearance_m=clr_all, min_clearance_flown_m=float(np.min(clr_all)) if clearance_fn is not None else math.nan,
            energy_j=tr.energy_j + float(e_hold[-1]), flown_distance_m=flown,
            max_cross_track_error_m=float(cte.max()), rms_cross_track_error_m=float(np.sqrt(np.mean(cte**2))),
            max_heading_rate_rad_s=float(np.max(np.abs(np.concatenate([tr.nu[:, 3], xh[:, 7]])))),
            straight_settled=np.concatenate([tr.straight_settled, np.zeros(len(th), dtype=bool)]),
            current_m_s=np.vstack([tr.current_m_s, ch]) if len(tr.current_m_s) else tr.current_m_s,
            collision_time_s=t_col, collision_point=p_col)
        if p_col is not None:
            tr = replace(tr, reached_goal=False, reason="collision", time_to_goal_s=math.nan)
    arr = arrival_metrics(region, tr.t, tr.eta, leg, hold_window_s)
    if tr.reached_goal and not arr.arrived_in_region:
        tr = replace(tr, reached_goal=False, reason="left the goal region")
    tr.arrival = arr
    return tr


def _hold_in_place(vehicle: Any, region: Any, p0: np.ndarray, gains: Any, clearance_fn, record_every: int,
                   current: Any, t0_s: float, hold_window_s: float, heading_rad: float) -> Any:
    """The flight of a vehicle that starts inside the region, at rest: the hold alone."""
    from .result import TrackResult, first_collision
    from .simulate import checked_current_grid

    grid = checked_current_grid(current, np.vstack([p0, p0 + 1.0]), hold_window_s + 60.0)
    x0 = np.zeros(8)
    x0[:3] = p0
    x0[3] = heading_rad
    n = int(math.ceil(hold_window_s / HOLD_DT_S))
    th, xh, tauh, ch, e = hold_kernel(vehicle.params_array(), gains.as_array(grid is not None), x0,
                                      np.ascontiguousarray(p0, dtype=np.float64), float(heading_rad), HOLD_DT_S, n,
                                      int(record_every), grid if grid is not None else _no_grid(), grid is not None,
                                      float(t0_s))
    t = np.concatenate([[0.0], th])
    x = np.vstack([x0, xh])
    pos = np.ascontiguousarray(x[:, :3])
    clr = (np.asarray(clearance_fn(pos), dtype=np.float64).reshape(-1) if clearance_fn is not None
           else np.full(len(pos), math.nan))
    cte = np.linalg.norm(pos - p0, axis=1)
    t_col, p_col = first_collision(t, pos, clr)
    tr = TrackResult(
        t=t, eta=np.ascontiguousarray(x[:, :4]), nu=np.ascontiguousarray(x[:, 4:]), tau=np.vstack([tauh[:1], tauh]),
        cross_track_error_m=cte, progress_m=np.zeros(len(t)), reached_goal=p_col is None,
        reason=None if p_col is None else "collision", time_to_goal_s=0.0 if p_col is None else math.nan,
        max_cross_track_error_m=float(cte.max()), rms_cross_track_error_m=float(np.sqrt(np.mean(cte**2))),
        max_heading_rate_rad_s=float(np.max(np.abs(x[:, 7]))), energy_j=float(e[-1]),
        min_clearance_flown_m=float(np.min(clr)) if clearance_fn is not None else math.nan, path_length_m=0.0,
        flown_distance_m=float(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum()), lookahead_m=gains.lookahead_m,
        dt=HOLD_DT_S, vehicle_name=vehicle.name, clearance_m=clr, collision_time_s=t_col, collision_point=p_col,
        current_m_s=np.vstack([ch[:1], ch]) if grid is not None else np.zeros((0, 3)))
    leg = ArrivalLeg(p0[None].copy(), p0.copy(), float(heading_rad), float(region.depth_inside(p0)[0]))
    arr = arrival_metrics(region, tr.t, tr.eta, leg, hold_window_s)
    if tr.reached_goal and not arr.arrived_in_region:
        from dataclasses import replace

        tr = replace(tr, reached_goal=False, reason="left the goal region")
    tr.arrival = arr
    return tr


def _no_grid():
    from .loop import no_current_grid

    return no_current_grid()
