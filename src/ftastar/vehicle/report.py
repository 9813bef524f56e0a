"""The track command's library side: fly a planned path, summarise the flight, write its files.

The command (``ftastar track``) only parses its options and calls, in order,
:func:`fly_plan` for each planner, :func:`track_summary` for the JSON object,
:func:`summary_line` for the human-readable line, :func:`write_track_files` for
``--out`` and :func:`track_exit_code` for the exit status.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..currents.base import CurrentField, CurrentGrid
from ..errors import EXIT_NO_PATH, EXIT_OK, EXIT_TRACK, InputError
from ..formatting import fmt_point, fmt_value, jsonable
from ..outputs import make_output_dir, write_text
from .guidance import ControllerGains, controller_settings
from .result import TrackResult
from .simulate import simulate_tracking

#: Columns of ``trajectory.csv``: one row per recorded sample (SI units, angles in degrees).
TRAJECTORY_COLUMNS = ("t_s", "x", "y", "z", "heading_deg", "pitch_deg", "speed_m_s", "yaw_rate_deg_s",
                      "cross_track_m")
#: Columns appended for a flight in a current (``speed_m_s`` is then the speed through the water).
CURRENT_COLUMNS = ("ground_speed_m_s", "current_x_m_s", "current_y_m_s", "current_z_m_s")
#: Columns appended when the world has a geographic frame (docs/frames.md): the heading as a compass
#: bearing from true north (degrees, clockwise), WGS84 latitude/longitude (degrees), depth below the sea
#: surface (m, positive down).
FRAME_COLUMNS = ("heading_bearing_deg", "lat_deg", "lon_deg", "depth_m")


def trajectory_columns(tr: TrackResult) -> tuple[str, ...]:
    """The CSV columns of ``tr``: :data:`TRAJECTORY_COLUMNS`, plus :data:`CURRENT_COLUMNS` in a current."""
    return TRAJECTORY_COLUMNS + (CURRENT_COLUMNS if _in_current(tr) else ())


def _in_current(tr: TrackResult) -> bool:
    return len(tr.current_m_s) == len(tr.t) > 0


def controller_settings_of(vehicle_spec: Any) -> dict:
    """The validated ``controller`` mapping of a scenario's ``vehicle:`` section (``{}`` without one)."""
    extra = getattr(vehicle_spec, "model_extra", None) or {}
    return controller_settings(extra.get("controller"))


def check_goal_tolerance(value: Any, option: str = "--goal-tolerance") -> float:
    """``value`` as a goal tolerance in metres: a finite number > 0, else InputError naming ``option``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(option, f"must be a distance in metres > 0, got {value!r}")
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise InputError(option, f"must be a finite distance in metres > 0, got {value!r}")
    return x


def fly_plan(setup: Any, result: Any, goal_tolerance_m: float = 2.0, *, option: str = "--goal-tolerance",
             record_every: int = 1, current: CurrentGrid | CurrentField | None = None,
             t0_s: float = 0.0) -> TrackResult:
    """Fly a planner's path on the scenario's vehicle with the scenario's controller settings.

    Parameters
    ----------
    setup : pipeline.Setup
        The prepared scenario (vehicle, world, scenario spec).
    result : PlanResult
        A found plan; ``result.samples`` (N, 3) is flown at
        ``result.stats["planned_speed_m_s"]`` when the planner slowed down,
        else at the vehicle's cruise speed.
    goal_tolerance_m : float
        Arrival tolerance, m (see :func:`~ftastar.vehicle.simulate_tracking`).
    option : str
        The option named when ``goal_tolerance_m`` is invalid.
    record_every : int
        Record every n-th step.
    current : CurrentGrid or CurrentField, optional
        The current to fly in (see :func:`~ftastar.vehicle.simulate_tracking`); None: still water.
    t0_s : float
        Departure time on the current's clock, s.

    Returns
    -------
    TrackResult
    """
    tol = check_goal_tolerance(goal_tolerance_m, option)
    speed = result.stats.get("planned_speed_m_s") if getattr(result, "stats", None) else None
    gains = ControllerGains.from_settings(setup.vehicle, controller_settings_of(setup.scenario.vehicle),
                                          speed_m_s=speed)
    problem = getattr(setup, "problem", None)  # a setup-like object without a problem flies to a point
    region = getattr(problem, "goal_region", None)
    if region is not None:  # enter the region, stop inside and hold (vehicle/arrival.py)
        from .arrival import fly_into_region

        heading = getattr(problem, "start_heading_rad", None)
        return fly_into_region(setup.vehicle, region, setup.world, result.samples, gains,
                               clearance_fn=setup.world.clearance, goal_tolerance_m=tol, record_every=record_every,
                               current=current, t0_s=t0_s, initial_heading_rad=heading or 0.0)
    return simulate_tracking(setup.vehicle, result.samples, clearance_fn=setup.world.clearance,
                             goal_tolerance_m=tol, gains=gains, record_every=record_every, current=current,
                             t0_s=t0_s)


def trajectory_table(tr: TrackResult) -> np.ndarray:
    """The recorded flight as a (T, 9) array in the order of :data:`TRAJECTORY_COLUMNS` (T, 13 in a current).

    ``pitch_deg`` is the flight-path angle ``atan2(w, sqrt(u^2 + v^2))`` (the
    4-DOF hull itself stays level); ``speed_m_s`` is ``||(u, v, w)||``.  In a
    current both are through the water, and :data:`CURRENT_COLUMNS` add the
    ground speed ``||ground_velocity||`` and the current's components (m/s).
    """
    u, v, w, r = tr.nu[:, 0], tr.nu[:, 1], tr.nu[:, 2], tr.nu[:, 3]
    cols = [
        tr.t, tr.eta[:, 0], tr.eta[:, 1], tr.eta[:, 2],
        np.degrees(np.unwrap(tr.eta[:, 3])),
        np.degrees(np.arctan2(w, np.hypot(u, v))),
        np.sqrt(u * u + v * v + w * w),
        np.degrees(r),
        tr.cross_track_error_m,
    ]
    if _in_current(tr):
        cols += [np.linalg.norm(tr.ground_velocity, axis=1), tr.current_m_s[:, 0], tr.current_m_s[:, 1],
                 tr.current_m_s[:, 2]]
    return np.column_stack(cols)


def frame_table(tr: TrackResult, frame: Any) -> np.ndarray:
    """The :data:`FRAME_COLUMNS` of a recorded flight in the world's geographic ``frame`` ((T, 4))."""
    lat, lon, depth = frame.to_latlon(np.asarray(tr.eta[:, :3], dtype=np.float64))
    bearing = frame.compass_bearing_deg(tr.eta[:, 3], xy=tr.eta[:, :2])
    return np.column_stack([bearing, lat, lon, depth])


def write_trajectory_csv(tr: TrackResult, path: str | os.PathLike, option: str = "--out",
                         frame: Any = None) -> Path:
    """Write :func:`trajectory_table` to ``path`` as CSV with a header row, atomically.

    With the world's geographic ``frame`` (:func:`ftastar.world.frames.frame_of`) the
    :data:`FRAME_COLUMNS` are appended.
    """
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    table = trajectory_table(tr)
    columns = trajectory_columns(tr)
    if frame is not None:
        table = np.hstack([table, frame_table(tr, frame)])
        columns = columns + FRAME_COLUMNS
    writer.writerow(columns)
    writer.writerows([[repr(float(x)) for x in row] for row in table])
    return write_text(path, buf.getvalue(), option)


def track_summary(planner: str, tr: TrackResult | None, plan: dict) -> dict:
    """The JSON object of one planner's flight: :meth:`TrackResult.to_dict` plus planner and plan.

    ``tr`` None (no path) gives ``reached_goal`` false with reason ``"no path"``.
    """
    if tr is None:
        return {"planner": planner, "reached_goal": False, "reason": "no path", "plan": plan}
    obj = tr.to_dict()
    obj["planner"] = planner
    obj["plan"] = plan
    return obj


def summary_line(obj: dict) -> str:
    """One human-readable line of a flight summary (from :func:`track_summary`)."""
    if obj.get("reached_goal"):
        head = f"reached goal   time {fmt_value(obj.get('time_to_goal_s'), ' s', 1)}"
    else:
        head = f"FAILED ({obj.get('reason')})   sim time {fmt_value(obj.get('sim_time_s'), ' s', 1)}"
        if obj.get("reason") == "collision":
            head += (f"   first contact at t = {fmt_value(obj.get('collision_time_s'), ' s', 1)}"
                     f" {fmt_point(obj['collision_point'])}")
        elif obj.get("reason") == "missed goal":
            head += (f"   crossed the goal plane {fmt_value(obj.get('goal_miss_m'), ' m')} from the goal"
                     f" (tolerance {fmt_value(obj.get('goal_tolerance_m'), ' m')})")
    return (f"  flown: {head}   max cross-track {fmt_value(obj.get('max_cross_track_error_m'), ' m')}"
            f"   rms {fmt_value(obj.get('rms_cross_track_error_m'), ' m')}"
            f"   min clearance flown {fmt_value(obj.get('min_clearance_flown_m'), ' m')}"
            f"   yaw-rate saturated {fmt_value(obj.get('max_yaw_rate_saturation_s'), ' s', 1)}"
            f"   heading oscillation {fmt_value(obj.get('heading_oscillation_deg'), ' deg')}"
            f"   energy {fmt_value(obj.get('energy_j'), ' J', 0)}"
            + (f"   max current {fmt_value(obj.get('max_current_m_s'), ' m/s')}"
               if (obj.get("max_current_m_s") or 0.0) > 0.0 else "")
            + (f"   in goal region {'yes' if obj.get('arrived_in_region') else 'NO'}"
               f" (after arrival: heading var {fmt_value(obj.get('heading_var_after_arrival_deg2'), ' deg^2', 3)},"
               f" position var {fmt_value(obj.get('position_var_after_arrival_m2'), ' m^2')})"
               if "arrived_in_region" in obj else ""))


def write_track_files(out_dir: str | os.PathLike, obj: dict, flights: dict[str, TrackResult],
                      main: str | None = None, option: str = "--out", frame: Any = None) -> list[Path]:
    """Write ``track.json`` and one trajectory CSV per flight into ``out_dir`` (atomically).

    The flight of planner ``main`` (default: the first) is ``trajectory.csv``;
    the others (compared planners) ``trajectory-<planner>.csv``; with a geographic
    ``frame`` they carry the bearing, lat/lon and depth columns too.  Returns the
    paths written.
    """
    out = make_output_dir(out_dir, option)
    files = [write_text(out / "track.json", json.dumps(jsonable(obj), indent=1, allow_nan=False), option)]
    if main is None and flights:
        main = next(iter(flights))
    for name, tr in flights.items():
        fname = "trajectory.csv" if name == main else f"trajectory-{_safe_name(name)}.csv"
        files.append(write_trajectory_csv(tr, out / fname, option, frame=frame))
    return files


def _safe_name(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in str(name))


def track_exit_code(found: bool, obj: dict) -> int:
    """EXIT_NO_PATH without a path, EXIT_OK when the goal was reached, else EXIT_TRACK."""
    if not found:
        return EXIT_NO_PATH
    return EXIT_OK if obj.get("reached_goal") else EXIT_TRACK
