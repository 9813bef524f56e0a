"""Replanning from the vehicle's pose in the closed loop: budget escalation, the rescues, the back-off astern.

:func:`replan_event` replans once from a pose and records a :class:`ReplanEvent`:
:func:`replan_escalating` continues a replan that hit its budget with larger budgets, takes a path
found after the last one, falls back to the planner's full plan from the pose and then to the
length-only kinodynamic rescue (:func:`length_only_rescue`). :func:`back_off_and_replan` is the
boxed-in escape: astern on the heading and depth, then a replan from where the vehicle stopped
(docs/decisions.md D23 (6)).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..formatting import json_float

#: The reason of a replan after a back-off (a replan event's ``reason``).
REASON_BACKED_OFF = "boxed in: backed off"


def thin(P: np.ndarray, n: int) -> np.ndarray:
    """At most about ``n`` rows of the points ``P`` (every k-th, the last kept), for JSON histories."""
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    if len(P) <= n:
        return P
    step = int(math.ceil(len(P) / n))
    return np.vstack([P[::step], P[-1:]])


@dataclass
class ReplanEvent:
    """One replan: when, where, why, how long it took and what it returned."""

    t_s: float
    position_m: np.ndarray
    heading_rad: float
    reason: str
    status: str
    found: bool
    replan_time_s: float
    update_time_s: float
    path_length_m: float
    message: str
    stats: dict
    samples: np.ndarray

    def to_dict(self, with_samples: bool = False) -> dict:
        """JSON-able summary (``samples`` thinned to <= 400 points when asked)."""
        out = {
            "t_s": json_float(self.t_s),
            "position_m": [json_float(v) for v in self.position_m],
            "heading_deg": json_float(math.degrees(self.heading_rad)),
            "reason": self.reason,
            "status": self.status,
            "found": bool(self.found),
            "replan_time_s": json_float(self.replan_time_s),
            "update_time_s": json_float(self.update_time_s),
            "path_length_m": json_float(self.path_length_m),
            "message": self.message,
            "incremental": self.stats.get("incremental"),
            "expansions": self.stats.get("expansions"),
        }
        for k in ("full_plan_failure", "rescue_failure"):  # a failed replan: what its fallbacks said
            if k in self.stats:
                out[k] = str(self.stats[k])
        if with_samples:
            out["samples"] = np.round(thin(self.samples, 400), 3).tolist()
        return out


#: A replan that hits its budget is continued with the budget times these factors (the vehicle would
#: slow down and hold meanwhile; the simulation treats the replan as instantaneous and reports its time).
BUDGET_ESCALATION = (4.0, 16.0)


def replan_event(replanner: Any, events: list, t_s: float, pose: np.ndarray, change: Any, budget_s: float,
                  reason: str, heading_free: bool = False) -> Any:
    """Replan from ``pose`` (x, y, z, heading) and record the event; returns the replanner's result.

    ``heading_free``: the vehicle has not left the start and the scenario leaves its start heading
    free, so the replan may leave in any direction (the event's heading is then NaN).
    """
    t_rp = time.perf_counter()
    heading = math.nan if heading_free else float(pose[3])
    res = replan_escalating(replanner, pose[:3].copy(), None if heading_free else heading, change, budget_s)
    events.append(ReplanEvent(
        t_s=t_s, position_m=pose[:3].copy(), heading_rad=heading, reason=reason, status=res.status,
        found=bool(res.found), replan_time_s=time.perf_counter() - t_rp,
        update_time_s=float(getattr(change, "time_s", 0.0) or 0.0),
        path_length_m=float(np.sum(np.linalg.norm(np.diff(res.samples, axis=0), axis=1))) if res.found else math.nan,
        message=res.message, stats=dict(res.stats),
        samples=np.asarray(res.samples if res.found else np.zeros((0, 3)))))
    return res


def replan_escalating(replanner: Any, position_m: np.ndarray, heading_rad: float | None, change: Any,
                       budget_s: float) -> Any:
    """``replanner.replan``; when it stops at its budget, go on with larger budgets (D* Lite keeps its state).

    When the fast replan fails otherwise (the smoothing cannot start on the vehicle's heading in a
    tight spot), the planner's own full ``plan`` from the vehicle's pose runs: for the improved
    FT-A* that is its risk search and its kinodynamic fallback (flyable by construction).
    """
    res = replanner.replan(position_m, heading_rad, change)
    try:
        for factor in BUDGET_ESCALATION:
            if res.found or res.status != "limit":
                break
            replanner.budget_s = budget_s * factor
            res = replanner.replan(position_m, heading_rad, None)
    finally:
        replanner.budget_s = budget_s
    if res.status == "limit" and res.stats.get("late_found") and res.samples is not None and len(res.samples):
        # the last, largest budget ran out after the path was found (checked like any replan): a path
        # late is better than holding; the time is reported as it was
        res.status = "found"
        res.stats["accepted_after_budget"] = True
    if res.found or res.status == "limit":
        return res
    problem = dataclasses.replace(replanner.problem, start_m=np.asarray(position_m, dtype=np.float64),
                                  start_heading_rad=None if heading_rad is None else float(heading_rad))
    try:
        full = replanner.planner.plan(problem)
    except InputError:  # the vehicle's own voxel is blocked in the updated map: the fast replan's answer stands
        return res
    if full.found:
        full.stats["full_plan_after"] = res.message
        return full
    # the kinodynamic search on length alone: a clearance-weighted search can spend its budget in
    # tight water where a shorter flyable path exists; any flyable path beats holding
    rescue = length_only_rescue(replanner, problem)
    if rescue is not None and rescue.found:
        rescue.stats["full_plan_after"] = f"{res.message}; full plan: {full.message}"
        return rescue
    # the fast replan's reason stays the message; what the two fallbacks said goes with it
    res.stats["full_plan_failure"] = full.message
    res.stats["rescue_failure"] = "could not run" if rescue is None else f"{rescue.status}: {rescue.message}"
    return res


#: Time budget of the length-only kinodynamic rescue after a failed replan, s.
RESCUE_BUDGET_S = 20.0


def length_only_rescue(replanner: Any, problem: Any) -> Any:
    """``hybrid-ft-astar`` with ``lam = 0`` (length only) from the vehicle's pose, or None if it cannot run."""
    from ..planners.registry import make_planner

    try:
        return make_planner("hybrid-ft-astar", lam=0.0, max_time_s=RESCUE_BUDGET_S).plan(problem)
    except InputError:
        return None


#: At most this many back-offs per flight, and the distance of one, in turning radii at cruise.
MAX_BACK_OFFS = 2
BACK_OFF_TURNING_RADII = 1.0


@dataclass
class BackOff:
    """A back-off flown (time from its start, s; states (n, 8)) and the replan from where it ended."""

    t: np.ndarray
    states: np.ndarray
    result: Any
    energy_j: float


def back_off_and_replan(setup: Any, world: Any, gains: Any, replanner: Any, events: list, state: np.ndarray,
                         t_s: float, pending: Any, st: Any) -> BackOff | None:
    """Back straight off (astern, heading and depth held) and replan from where the vehicle stops.

    Tried when a replan finds no path from the vehicle's pose: a vehicle boxed in ahead by what
    it has just sensed (every flyable turn blocked at its turning radius) has room behind it. The
    back-off's whole track, the stopping run forward included, must keep the hull inside the world
    and (plus half a voxel) off the map's surfaces; otherwise None: the vehicle holds.
    """
    from ..vehicle.manoeuvres import back_off

    radius = float(setup.limits.radius_m)
    distance = BACK_OFF_TURNING_RADII * float(setup.limits.turning_radius_m)
    current = None
    if setup.current is not None:
        from ..vehicle.simulate import checked_current_grid

        current = checked_current_grid(setup.current, state[None, :3], 180.0, margin_m=distance + 10.0)
    t, S = back_off(setup.vehicle, gains, state, distance, dt=st.dt, current=current, t0_s=t_s)
    # an emergency manoeuvre: the hull (plus half a voxel for the map's resolution) must stay off the
    # map's surfaces; the inflated map's extra safety margin is what the vehicle is already inside
    keep_off = radius + 0.5 * float(np.max(world.grid.resolution))
    g = world.grid
    inside = bool(np.all((S[:, :3] >= g.origin + radius) & (S[:, :3] <= g.upper_m - radius)))  # the hull in the world
    if len(S) < 2 or not inside or float(np.min(world.clearance(np.ascontiguousarray(S[:, :3])))) < keep_off:
        return None
    energy = float(np.sum(setup.vehicle.power_w(np.abs(S[:-1, 4])))) * st.dt
    res = replan_event(replanner, events, t_s + float(t[-1]), S[-1, :4], pending, st.budget_s,
                        REASON_BACKED_OFF)
    return BackOff(t=t, states=S, result=res, energy_j=energy)
