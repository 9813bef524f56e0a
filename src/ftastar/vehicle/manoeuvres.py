"""Open-loop manoeuvres that check the model against its analytic limits: thrust histories, turning circles."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..currents.base import CurrentGrid
from ..errors import InputError
from .guidance import ControllerGains, heading_control, heave_control, speed_control, sway_control
from .loop import as_kernel_grid, no_current_grid
from .model import AUV4DOF, P_TR_MAX, rk4_step, rk4_step_current, saturate_tau


@njit(cache=True)
def _open_loop_kernel(p, x0, taus, dt, grid, t0, has_current):
    """Integrate eq. 8 under a thrust sequence; in a current (``has_current``) in the water frame."""
    n = taus.shape[0]
    out = np.empty((n + 1, 8))
    state = x0.copy()
    work = np.zeros((5, 8))
    tau = np.zeros(4)
    out[0] = state
    for i in range(n):
        for j in range(4):
            tau[j] = taus[i, j]
        if has_current:
            rk4_step_current(state, tau, p, dt, work, grid, t0 + i * dt)
        else:
            rk4_step(state, tau, p, dt, work)
        out[i + 1] = state
    return out


@njit(cache=True, inline="always")
def _autopilots(p, g, state, u_d, psi_d, integ, dt, tau):
    """Speed, sway (fully actuated only) and heading autopilots: ``tau[0]``, ``tau[1]``, ``tau[3]``.

    ``integ = [surge, sway, heading]`` integrators, updated in place.
    """
    u = state[4]
    v = state[5]
    r = state[7]
    tau[0], integ[0] = speed_control(p, g, u_d, u, v, r, integ[0], dt)
    tau[1], integ[1] = sway_control(p, g, u, v, r, integ[1], dt)
    tau[3], integ[2] = heading_control(p, g, state[3], psi_d, r, 0.0, integ[2], dt)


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
    integ = np.zeros(3)
    psi0 = x0[3]
    out[0] = state
    for i in range(n):
        _autopilots(p, g, state, u_d, psi0, integ, dt, tau)
        tau[2] = 0.0
        if i >= n_settle:
            tau[3] = sign * p[P_TR_MAX]
        saturate_tau(tau, p, tau_s)
        taus[i] = tau_s
        rk4_step(state, tau_s, p, dt, work)
        out[i + 1] = state
    return out, taus



@njit(cache=True)
def _back_off_kernel(p, g, x0, u_back, distance, n_max, dt, grid, t0, has_current):
    """Astern at ``u_back`` (< 0) on the heading and depth of ``x0`` until ``distance`` is covered, then stop.

    Speed, heading, heave (w = 0) and, when fully actuated, sway autopilots; the run ends when the
    horizontal distance from the start reaches ``distance`` and the surge speed has been brought back
    to >= 0 (the speed reference switches to 0 there), or after ``n_max`` steps.
    """
    out = np.empty((n_max + 1, 8))
    state = x0.copy()
    work = np.zeros((5, 8))
    tau = np.zeros(4)
    tau_s = np.zeros(4)
    integ = np.zeros(3)
    i_w = 0.0
    psi0 = x0[3]
    out[0] = state
    u_d = u_back
    n = 0
    for i in range(n_max):
        if (state[0] - x0[0]) ** 2 + (state[1] - x0[1]) ** 2 >= distance * distance:
            u_d = 0.0
        if u_d == 0.0 and state[4] >= -1e-3:
            break
        _autopilots(p, g, state, u_d, psi0, integ, dt, tau)
        tau[2], i_w = heave_control(p, g, 0.0, state[6], i_w, dt)
        saturate_tau(tau, p, tau_s)
        if has_current:
            rk4_step_current(state, tau_s, p, dt, work, grid, t0 + i * dt)
        else:
            rk4_step(state, tau_s, p, dt, work)
        out[i + 1] = state
        n = i + 1
    return out[:n + 1].copy()


def back_off(vehicle: AUV4DOF, gains: ControllerGains, state0, distance_m: float, *, speed_m_s: float = 0.3,
             dt: float = 0.05, time_limit_s: float = 180.0, current: CurrentGrid | None = None,
             t0_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Back straight off: astern on the current heading and depth for ``distance_m`` metres, then stop.

    What a vehicle does when the map shows it boxed in ahead (every flyable turn blocked): the
    propeller astern (``T_u_reverse_max``) with the heading and depth held by the autopilots. The
    run starts from the full state ``state0`` (a vehicle still making way forward is first
    brought to a stop by the astern thrust), ends at rest (surge speed >= 0 after the reference
    is set to 0 at ``distance_m``) or at ``time_limit_s``.

    Parameters
    ----------
    vehicle : AUV4DOF
    gains : ControllerGains
    state0 : array_like (8,)
        ``[x, y, z, psi, u, v, w, r]`` (m, rad, m/s, rad/s).
    distance_m : float
        Horizontal distance to back off, m (> 0).
    speed_m_s : float
        Astern speed, m/s (> 0; flown as surge ``-speed_m_s``).

    Returns
    -------
    (t (n,), states (n, 8)) : the time from the start (s) and the states.
    """
    if not (distance_m > 0 and math.isfinite(distance_m)):
        raise InputError("distance_m", f"must be a positive number of metres, got {distance_m!r}")
    if not (0 < speed_m_s <= vehicle.max_speed_m_s):
        raise InputError("speed_m_s", f"must be in (0, {vehicle.max_speed_m_s:.4g}] m/s, got {speed_m_s!r}")
    x0 = np.array(state0, dtype=np.float64).reshape(8)
    n_max = max(int(round(time_limit_s / dt)), 1)
    grid = no_current_grid() if current is None else as_kernel_grid(current)
    states = _back_off_kernel(vehicle.params_array(), gains.as_array(current is not None), x0, -float(speed_m_s),
                              float(distance_m), n_max, float(dt), grid, float(t0_s), current is not None)
    return np.arange(len(states)) * dt, states


def simulate_open_loop(vehicle: AUV4DOF, state0, tau, duration_s: float, dt: float = 0.05, *,
                       current: CurrentGrid | None = None, t0_s: float = 0.0):
    """Integrate eq. 8 under a given thrust history (RK4, thrust held over each step).

    ``tau`` is a constant (4,) or a per-step (n, 4) array with
    ``n = round(duration_s / dt)``.  Returns ``(t (n+1,), states (n+1, 8))``.
    With a ``current`` grid the state's velocities are relative to the water and the
    kinematics add the current at time ``t0_s + t`` (docs/vehicle.md section 9).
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
    grid = no_current_grid() if current is None else as_kernel_grid(current)
    states = _open_loop_kernel(vehicle.params_array(), x0, taus, float(dt), grid, float(t0_s), current is not None)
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
