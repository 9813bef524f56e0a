"""Closed-loop simulation: a planner's path flown by the 4-DOF AUV under LOS + PID.

:func:`simulate_tracking` is the entry point; the whole loop (guidance,
autopilots, fixed-step RK4 of eq. 8) runs inside one numba-compiled kernel.
:func:`turning_circle` and :func:`simulate_open_loop` are the manoeuvres used to
check the model against its analytic limits.

Paths are ``(N, 3)`` arrays of points ``(x, y, z)`` in metres, z up (the
planner's world frame), typically ~0.5 m apart.  Raw grid paths with sharp
corners and vertical steps are accepted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..errors import InputError
from ..path.polyline import segment_headings
from .guidance import (
    G_BETA_COMP,
    G_LOOKAHEAD,
    G_R_LIM,
    G_RATE_TF,
    G_SLOWDOWN,
    G_U_D,
    G_U_MIN,
    G_W_LIM,
    G_WINDOW,
    ControllerGains,
    cross_track_error,
    heading_control,
    heave_control,
    los_course,
    project_on_path,
    segment_distance2,
    speed_control,
    sway_control,
    wrap_to_pi,
)
from .model import AUV4DOF, P_TR_MAX, rk4_step, saturate_tau

STATUS_REACHED = 1
STATUS_TIMEOUT = 2
STATUS_DIVERGED = 3
_REASONS = {STATUS_REACHED: None, STATUS_TIMEOUT: "timeout", STATUS_DIVERGED: "diverged"}


# ---------------------------------------------------------------------------
# path preprocessing and geometry
# ---------------------------------------------------------------------------
def _prepare_path(path_xyz) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validated path without repeated points, cumulative arc length, per-segment
    horizontal tangent angle (inherited from the next non-vertical segment for
    vertical ones) and slope angle."""
    try:
        path = np.array(path_xyz, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError("path_xyz", f"must be an (N, 3) array of numbers: {exc}") from None
    if path.ndim != 2 or path.shape[1] != 3:
        raise InputError("path_xyz", f"must have shape (N, 3), got {path.shape}")
    if not np.all(np.isfinite(path)):
        raise InputError("path_xyz", "contains non-finite values")
    keep = np.ones(len(path), dtype=bool)
    if len(path) > 1:
        keep[1:] = np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-9
    path = np.ascontiguousarray(path[keep])
    if len(path) < 2:
        raise InputError("path_xyz", "needs at least two distinct points")
    d = np.diff(path, axis=0)
    seg_len = np.linalg.norm(d, axis=1)
    s_cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    dh = np.hypot(d[:, 0], d[:, 1])
    chi = segment_headings(path, 1e-6, fill="next")  # vertical segments: the next non-vertical one's
    gamma = np.arctan2(d[:, 2], dh)
    return path, s_cum, np.ascontiguousarray(chi), np.ascontiguousarray(gamma)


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


# ---------------------------------------------------------------------------
# the compiled closed loop
# ---------------------------------------------------------------------------
@njit(cache=True)
def _track_kernel(p, g, path, s_cum, seg_chi, seg_gamma, x0, dt, n_steps, goal_tol, div_lim, stride):
    nseg = path.shape[0] - 1
    s_total = s_cum[nseg]
    n_rec_max = n_steps // stride + 2
    rec_t = np.empty(n_rec_max)
    rec_x = np.empty((n_rec_max, 8))
    rec_tau = np.empty((n_rec_max, 4))
    rec_s = np.empty(n_rec_max)
    state = x0.copy()
    tau = np.zeros(4)
    tau_s = np.zeros(4)
    work = np.zeros((5, 8))
    lookahead = g[G_LOOKAHEAD]
    window = g[G_WINDOW]
    u_cruise = g[G_U_D]
    gx = path[nseg, 0]
    gy = path[nseg, 1]
    gz = path[nseg, 2]
    reach_zone = max(2.0 * goal_tol, lookahead)
    k = 0
    i_u = 0.0
    i_v = 0.0
    i_w = 0.0
    i_psi = 0.0
    psi_d_prev = 0.0
    r_d = 0.0
    first = True
    energy = 0.0
    status = STATUS_TIMEOUT
    t_goal = np.nan
    n_rec = 0
    for step in range(n_steps + 1):
        t = step * dt
        px = state[0]
        py = state[1]
        pz = state[2]
        psi = state[3]
        u = state[4]
        v = state[5]
        w = state[6]
        r = state[7]
        k, tp, dist = project_on_path(path, s_cum, k, px, py, pz, window)
        s_proj = s_cum[k] + tp * (s_cum[k + 1] - s_cum[k])
        remaining = s_total - s_proj
        dgoal = math.sqrt((px - gx) ** 2 + (py - gy) ** 2 + (pz - gz) ** 2)
        done = False
        if dgoal <= goal_tol and remaining <= reach_zone:
            status = STATUS_REACHED
            t_goal = t
            done = True
        elif dist > div_lim:
            status = STATUS_DIVERGED
            done = True
        elif step == n_steps:
            status = STATUS_TIMEOUT
            done = True
        if done:
            tau_s[:] = 0.0
        else:
            # ---- guidance -------------------------------------------------
            chi_p = seg_chi[k]
            homing = False
            if k == nseg - 1 and tp >= 1.0:
                along = (px - gx) * math.cos(chi_p) + (py - gy) * math.sin(chi_p)
                homing = along > 0.0
            if homing:  # passed the end of the path outside the goal tolerance: home on the goal
                chi_d = math.atan2(gy - py, gx - px)
                z_p = gz
                gam_p = 0.0
            else:
                e = cross_track_error(px, py, path[k, 0], path[k, 1], chi_p)
                chi_d = los_course(e, chi_p, lookahead)
                z_p = path[k, 2] + tp * (path[k + 1, 2] - path[k, 2])
                gam_p = seg_gamma[k]
            beta = 0.0
            if g[G_BETA_COMP] > 0.0 and u > 0.2:
                beta = math.atan2(v, u)
            psi_d = wrap_to_pi(chi_d - beta)
            if first:
                psi_d_prev = psi_d
                first = False
            r_raw = wrap_to_pi(psi_d - psi_d_prev) / dt
            r_lim = g[G_R_LIM]
            if r_raw > r_lim:
                r_raw = r_lim
            elif r_raw < -r_lim:
                r_raw = -r_lim
            r_d += dt / max(g[G_RATE_TF], dt) * (r_raw - r_d)
            psi_d_prev = psi_d
            gam_d = gam_p + math.atan((z_p - pz) / lookahead)
            lim_g = 0.5 * math.pi - 1e-3
            if gam_d > lim_g:
                gam_d = lim_g
            elif gam_d < -lim_g:
                gam_d = -lim_g
            u_h = math.sqrt(u * u + v * v)
            w_d = u_h * math.tan(gam_d)
            w_lim = g[G_W_LIM]
            if w_d > w_lim:
                w_d = w_lim
            elif w_d < -w_lim:
                w_d = -w_lim
            u_d = u_cruise
            if g[G_SLOWDOWN] > 0.0:
                frac = remaining / g[G_SLOWDOWN]
                if frac < 1.0:
                    u_d = max(g[G_U_MIN], u_cruise * frac)
            # ---- autopilots ----------------------------------------------
            tau[0], i_u = speed_control(p, g, u_d, u, v, r, i_u, dt)
            tau[1], i_v = sway_control(p, g, u, v, r, i_v, dt)
            tau[2], i_w = heave_control(p, g, w_d, w, i_w, dt)
            tau[3], i_psi = heading_control(p, g, psi, psi_d, r, r_d, i_psi, dt)
            saturate_tau(tau, p, tau_s)
        if step % stride == 0 or done:
            rec_t[n_rec] = t
            for i in range(8):
                rec_x[n_rec, i] = state[i]
            for i in range(4):
                rec_tau[n_rec, i] = tau_s[i]
            rec_s[n_rec] = s_proj
            n_rec += 1
        if done:
            break
        energy += abs(tau_s[0] * u + tau_s[1] * v + tau_s[2] * w + tau_s[3] * r) * dt
        rk4_step(state, tau_s, p, dt, work)
    return rec_t[:n_rec], rec_x[:n_rec], rec_tau[:n_rec], rec_s[:n_rec], status, t_goal, energy


@njit(cache=True)
def _open_loop_kernel(p, x0, taus, dt):
    n = taus.shape[0]
    out = np.empty((n + 1, 8))
    state = x0.copy()
    work = np.zeros((5, 8))
    tau = np.zeros(4)
    out[0] = state
    for i in range(n):
        for j in range(4):
            tau[j] = taus[i, j]
        rk4_step(state, tau, p, dt, work)
        out[i + 1] = state
    return out


@njit(cache=True)
def _turn_kernel(p, g, x0, u_d, n_settle, n_turn, dt, sign):
    """Straight run at ``u_d`` for ``n_settle`` steps, then constant full yaw moment
    (speed and, if fully actuated, sway autopilots still active)."""
    n = n_settle + n_turn
    out = np.empty((n + 1, 8))
    taus = np.zeros((n + 1, 4))
    state = x0.copy()
    work = np.zeros((5, 8))
    tau = np.zeros(4)
    tau_s = np.zeros(4)
    i_u = 0.0
    i_v = 0.0
    i_psi = 0.0
    psi0 = x0[3]
    out[0] = state
    for i in range(n):
        u = state[4]
        v = state[5]
        r = state[7]
        tau[0], i_u = speed_control(p, g, u_d, u, v, r, i_u, dt)
        tau[1], i_v = sway_control(p, g, u, v, r, i_v, dt)
        tau[2] = 0.0
        if i < n_settle:
            tau[3], i_psi = heading_control(p, g, state[3], psi0, r, 0.0, i_psi, dt)
        else:
            tau[3] = sign * p[P_TR_MAX]
        saturate_tau(tau, p, tau_s)
        taus[i] = tau_s
        rk4_step(state, tau_s, p, dt, work)
        out[i + 1] = state
    return out, taus


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------
def _json_float(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass
class TrackResult:
    """Time series and metrics of one closed-loop run.

    Arrays have one row per recorded sample (every ``record_every`` steps and
    the final step).  ``cross_track_error_m`` is the 3-D distance to the nearest
    point of the whole path polyline; ``progress_m`` the arc length of the
    guidance projection (monotone segment index).
    """

    t: np.ndarray
    eta: np.ndarray  # (T, 4): x, y, z, psi
    nu: np.ndarray  # (T, 4): u, v, w, r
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
    extra: dict = field(default_factory=dict)

    @property
    def position(self) -> np.ndarray:
        return self.eta[:, :3]

    def to_dict(self) -> dict:
        """JSON-serialisable summary (non-finite numbers become ``None``)."""
        return {
            "reached_goal": bool(self.reached_goal),
            "reason": self.reason,
            "time_to_goal_s": _json_float(self.time_to_goal_s),
            "max_cross_track_error_m": _json_float(self.max_cross_track_error_m),
            "rms_cross_track_error_m": _json_float(self.rms_cross_track_error_m),
            "min_clearance_flown_m": _json_float(self.min_clearance_flown_m),
            "energy_j": _json_float(self.energy_j),
            "max_heading_rate_deg_s": _json_float(math.degrees(self.max_heading_rate_rad_s)),
            "path_length_m": _json_float(self.path_length_m),
            "flown_distance_m": _json_float(self.flown_distance_m),
            "sim_time_s": _json_float(self.t[-1] if len(self.t) else 0.0),
            "lookahead_m": _json_float(self.lookahead_m),
            "vehicle": self.vehicle_name,
        }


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
        Reached when within this 3-D distance of the last point (and near the
        end in arc length).
    clearance_fn : callable, optional
        ``clearance_fn(points (K, 3)) -> (K,)`` distance to obstacle surfaces;
        its minimum over the flown samples is ``min_clearance_flown_m`` (nan
        without it).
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
    record_every : int
        Record every n-th step (the final step is always recorded).
    """
    for name, val in (("dt", dt), ("goal_tolerance_m", goal_tolerance_m), ("divergence_limit_m", divergence_limit_m)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise InputError(name, f"must be a finite number > 0, got {val!r}")
    if not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InputError("record_every", f"must be an integer >= 1, got {record_every!r}")
    path, s_cum, seg_chi, seg_gamma = _prepare_path(path_xyz)
    if gains is None:
        if speed_m_s is not None and not (0 < speed_m_s <= vehicle.max_speed_m_s * (1 + 1e-9)):
            raise InputError("speed_m_s", f"must be in (0, {vehicle.max_speed_m_s:.4g}] m/s, got {speed_m_s!r}")
        gains = ControllerGains.for_vehicle(vehicle, lookahead_m=lookahead_m, speed_m_s=speed_m_s)
    length = float(s_cum[-1])
    if time_limit_s is None:
        time_limit_s = 3.0 * length / gains.speed_m_s + 60.0
    if not (math.isfinite(time_limit_s) and time_limit_s > 0):
        raise InputError("time_limit_s", f"must be a finite number > 0, got {time_limit_s!r}")
    n_steps = int(math.ceil(time_limit_s / dt))
    x0 = _initial_state(vehicle, path, seg_chi, initial_state, initial_speed_m_s if initial_speed_m_s is not None
                        else gains.speed_m_s)
    t, x, tau, s, status, t_goal, energy = _track_kernel(
        vehicle.params_array(), gains.as_array(), path, s_cum, seg_chi, seg_gamma, x0,
        float(dt), n_steps, float(goal_tolerance_m), float(divergence_limit_m), int(record_every),
    )
    pos = np.ascontiguousarray(x[:, :3])
    cte = polyline_distance(pos, path)
    if clearance_fn is not None:
        clr = np.asarray(clearance_fn(pos), dtype=np.float64).reshape(-1)
        if clr.shape != (len(pos),):
            raise InputError("clearance_fn", f"must return one distance per point, got shape {clr.shape}")
        min_clear = float(np.min(clr))
    else:
        min_clear = math.nan
    flown = float(np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1))) if len(pos) > 1 else 0.0
    return TrackResult(
        t=t,
        eta=np.ascontiguousarray(x[:, :4]),
        nu=np.ascontiguousarray(x[:, 4:]),
        tau=tau,
        cross_track_error_m=cte,
        progress_m=s,
        reached_goal=status == STATUS_REACHED,
        reason=_REASONS[status],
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
    )


def simulate_open_loop(vehicle: AUV4DOF, state0, tau, duration_s: float, dt: float = 0.05):
    """Integrate eq. 8 under a given thrust history (RK4, thrust held over each step).

    ``tau`` is a constant (4,) or a per-step (n, 4) array with
    ``n = round(duration_s / dt)``.  Returns ``(t (n+1,), states (n+1, 8))``.
    """
    n = int(round(duration_s / dt))
    if n < 1:
        raise InputError("duration_s", f"must cover at least one step of dt = {dt}")
    x0 = np.array(state0, dtype=np.float64).reshape(8)
    tau = np.asarray(tau, dtype=np.float64)
    if tau.shape == (4,):
        taus = np.ascontiguousarray(np.broadcast_to(tau, (n, 4)))
    elif tau.shape == (n, 4):
        taus = np.ascontiguousarray(tau)
    else:
        raise InputError("tau", f"must have shape (4,) or ({n}, 4), got {tau.shape}")
    states = _open_loop_kernel(vehicle.params_array(), x0, taus, float(dt))
    return np.arange(n + 1) * dt, states


def fit_circle(x, y) -> tuple[float, float, float]:
    """Least-squares (Kasa) circle through points: ``(xc, yc, radius)``."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    a = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    xc, yc = sol[0] / 2.0, sol[1] / 2.0
    return float(xc), float(yc), float(math.sqrt(sol[2] + xc * xc + yc * yc))


def turning_circle(
    vehicle: AUV4DOF,
    speed_m_s: float | None = None,
    duration_s: float = 120.0,
    *,
    dt: float = 0.05,
    settle_s: float = 20.0,
    direction: int = 1,
    return_details: bool = False,
):
    """Turning-circle manoeuvre: measured steady radius at full yaw moment.

    The vehicle runs straight at ``speed_m_s`` (default cruise) for
    ``settle_s``, then holds ``T_r = +-T_r_max`` for ``duration_s`` while the
    speed autopilot keeps the surge speed (and, if fully actuated, the sway
    autopilot holds ``v = 0``).  A circle is fitted (least squares) to the
    second half of the turn, after the transient.  Returns the radius in
    metres, or ``(radius, details)`` with ``return_details=True``.
    """
    speed = vehicle.cruise_speed_m_s if speed_m_s is None else float(speed_m_s)
    if not (0 < speed <= vehicle.max_speed_m_s * (1 + 1e-9)):
        raise InputError("speed_m_s", f"must be in (0, {vehicle.max_speed_m_s:.4g}] m/s, got {speed_m_s!r}")
    if direction not in (1, -1):
        raise InputError("direction", "must be +1 (left) or -1 (right)")
    gains = ControllerGains.for_vehicle(vehicle, speed_m_s=speed)
    x0 = np.zeros(8)
    x0[4] = speed
    n_settle = int(round(settle_s / dt))
    n_turn = int(round(duration_s / dt))
    states, taus = _turn_kernel(vehicle.params_array(), gains.as_array(), x0, speed, n_settle, n_turn, float(dt),
                                float(direction))
    turn = states[n_settle + n_turn // 2:]
    xc, yc, radius = fit_circle(turn[:, 0], turn[:, 1])
    if not return_details:
        return radius
    details = {
        "t": np.arange(len(states)) * dt,
        "states": states,
        "tau": taus,
        "centre": (xc, yc),
        "u_mean": float(turn[:, 4].mean()),
        "v_mean": float(turn[:, 5].mean()),
        "r_mean": float(turn[:, 7].mean()),
        "radius_spread_m": float(np.ptp(np.hypot(turn[:, 0] - xc, turn[:, 1] - yc))),
    }
    return radius, details
