"""Scenario -> world -> problem -> planner -> metrics, as one call for every command."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .formatting import jsonable
from .metrics import path_metrics
from .planners import Limits, PlanningProblem, PlanResult, make_planner
from .world.frames import frame_of
from .world.goal_region import goal_region_of, representative_point
from .world.scenario import Scenario, load_scenario
from .world.world import World, build_world


@dataclass
class Setup:
    """A scenario made ready to plan: the world, the vehicle and the problem."""

    scenario: Scenario
    world: World
    vehicle: Any  # ftastar.vehicle.AUV4DOF
    limits: Limits
    problem: PlanningProblem
    timings: dict = field(default_factory=dict)
    #: the scenario's water current (:class:`ftastar.currents.CurrentField`), None in still water
    current: Any = None


def vehicle_from_spec(spec):
    """The vehicle model named by a scenario's ``vehicle`` section, with overrides."""
    from .vehicle import make_vehicle
    from .vehicle.guidance import controller_settings

    extra = {k: v for k, v in (spec.model_extra or {}).items()}
    controller_settings(extra.pop("controller", None))  # vehicle.controller: checked here, used by track
    try:
        return make_vehicle(spec.model, **extra)
    except InputError as err:
        raise InputError(err.field if err.field.startswith("vehicle") else f"vehicle.{err.field}", err.problem) from None
    except ValueError as err:
        raise InputError("vehicle", str(err)) from None


def limits_of(vehicle, spec=None) -> Limits:
    """Planner limits from the vehicle's derived ones, with the scenario's planning margins."""
    lim = vehicle.limits()
    turn_margin = spec.turn_radius_margin if spec is not None else 1.0
    pitch_margin = spec.pitch_margin if spec is not None else 1.0
    return Limits(
        radius_m=float(lim.radius_m),
        turning_radius_m=float(lim.min_turning_radius_m) * turn_margin,
        max_pitch_rad=float(lim.max_pitch_rad) * pitch_margin,
        cruise_speed_m_s=float(lim.cruise_speed_m_s),
        max_accel_m_s2=float(lim.max_accel_m_s2),
        max_thrust_n=float(lim.max_thrust_n),
        cruise_thrust_n=float(vehicle.X_u * lim.cruise_speed_m_s + vehicle.X_uu * lim.cruise_speed_m_s**2),
        slow_profiles=slow_profiles(vehicle, lim.cruise_speed_m_s, turn_margin, pitch_margin),
        hotel_power_w=float(vehicle.hotel_power_w),
        drag_lin_n_s_m=float(vehicle.X_u),
        drag_quad_n_s2_m2=float(vehicle.X_uu),
        propulsive_efficiency=float(vehicle.propulsive_efficiency),
        max_speed_m_s=float(vehicle.max_speed_m_s),
    )


def slow_profiles(vehicle, cruise_m_s: float, turn_margin: float, pitch_margin: float,
                  fractions=(2 / 3, 1 / 3)) -> tuple:
    """(speed, turning radius, climb limit) at fractions of cruise speed, with the planning margins.

    A slower vehicle turns tighter (yaw moment is limited, eq. 8) and climbs steeper
    (heave speed over surge speed); the improved FT-A* uses these when a path
    cannot be smoothed at cruise speed.
    """
    import math

    out = []
    for f in fractions:
        u = f * cruise_m_s
        r = float(vehicle.min_turning_radius_m(u)) * turn_margin
        p = min(math.atan2(vehicle.max_heave_speed_m_s, u), math.radians(80.0)) * pitch_margin
        out.append((u, r, p))
    return tuple(out)


def prepare(scenario: Scenario | str | Path, seed: int = 0, max_memory_bytes: int | str | None = "auto") -> Setup:
    """Build the world and planning problem of a scenario (validating start and goal).

    Parameters
    ----------
    scenario : Scenario, str or Path
        A scenario, a YAML file or a bundled name.
    seed : int
        Seed of the problem (stochastic planners).
    max_memory_bytes : int, "auto" or None
        Cap on the whole process (bytes; ``"auto"``: 80 % of the memory available now;
        None: no cap).  What the process holds after the world is built is subtracted;
        the rest is the search budget (``world.caches.max_state_bytes``): a search that
        would pass it stops with status ``limit`` and says how far it got.
    """
    from .world.grid import DEFAULT_MEMORY_FRACTION, available_memory_bytes, process_rss_bytes

    if max_memory_bytes == "auto":
        max_memory_bytes = int(DEFAULT_MEMORY_FRACTION * (available_memory_bytes() + process_rss_bytes()))
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    t0 = time.perf_counter()
    vehicle = vehicle_from_spec(sc.vehicle)
    limits = limits_of(vehicle, sc.vehicle)
    base_dir = str(Path(sc.source_path).parent) if sc.source_path else None
    world = build_world(sc.world, limits.radius_m, sc.vehicle.safety_margin_m,
                        sc.vehicle.conservative_inflation, base_dir=base_dir, storage=sc.world.storage or "auto",
                        scenario=sc)
    terrain: Any = world.terrain
    frame = frame_of(world, sc)  # a 'datum:' beside a geographic terrain is refused before any planning
    region = goal_region_of(sc, world)
    # a goal region: resolve the start alone (the terrain checks a goal point the same way as the start)
    ends = sc if region is None else sc.model_copy(update={"goal": sc.start, "goal_latlon": sc.start_latlon})
    if terrain is None:
        start_in, goal_in = (_local_endpoint(ends, w, frame) for w in ("start", "goal"))
    else:
        start_in, goal_in = terrain.resolve_endpoints(ends)
    start = world.check_endpoint("start", start_in)
    goal = world.check_endpoint("goal", goal_in) if region is None else representative_point(world, region, start)
    problem = PlanningProblem(world, start, goal, limits, sc.name, seed,
                              None if sc.start_heading_deg is None else math.radians(sc.start_heading_deg),
                              None if sc.goal_heading_deg is None else math.radians(sc.goal_heading_deg))
    problem.goal_region = region
    problem.current = scenario_current(sc, world, problem)
    if max_memory_bytes is not None:
        world.caches.max_memory_bytes = int(max_memory_bytes)
        world.caches.max_state_bytes = max(0, int(max_memory_bytes) - process_rss_bytes())
    timings = dict(world.timings)
    timings["world_total_s"] = time.perf_counter() - t0
    return Setup(sc, world, vehicle, limits, problem, timings, problem.current)


def _local_endpoint(sc: Scenario, which: str, frame: Any) -> Any:
    """``start``/``goal`` in metres: the point, or its ``*_latlon`` through the world's frame (a ``datum:``)."""
    p = getattr(sc, which)
    ll = getattr(sc, which + "_latlon")
    if p is not None or ll is None:
        return p
    if frame is None:
        raise InputError(f"{which}_latlon", "needs a geographic frame: a 'datum: {lat, lon}' or a terrain "
                                            f"(or give '{which}' in metres)")
    return frame.from_latlon(*ll)


def scenario_current(sc: Scenario, world: World, problem: PlanningProblem):
    """The scenario's current field (checked to cover the world and the plan's horizon), or None."""
    if sc.currents is None:
        return None
    from .currents.build import check_coverage, current_of_scenario
    from .planners.travel import horizon_s

    current = current_of_scenario(sc, world)
    check_coverage(current, world, horizon_s(problem))
    return current


def planner_for(setup: Setup, name: str | None = None, params: dict | None = None):
    """The scenario's planner (``planner`` section) unless ``name`` overrides it."""
    spec = setup.scenario.planner
    if name is None or name == spec.name:
        name = spec.name
        merged = dict(spec.model_extra or {})
    else:
        merged = {}
    merged.update(params or {})
    return make_planner(name, **merged)


def run(setup: Setup, planner_name: str | None = None, params: dict | None = None) -> tuple[PlanResult, dict]:
    """Plan a prepared scenario and compute the path metrics."""
    from .planners.travel import report_travel

    planner = planner_for(setup, planner_name, params)
    result = planner.plan(setup.problem)
    if setup.problem.goal_region is not None and result.found:
        note_goal_region(setup.problem, result, bool(getattr(planner, "supports_goal_region", False)))
    metrics = path_metrics(setup.world, result, safety_fn=reference_safety(setup))
    objective = str(result.stats.get("objective", "distance"))
    report_travel(setup.problem, result, objective)
    metrics.update({k: result.stats.get(k) for k in ("objective", "travel_time_s", "energy_j", "max_current_m_s")})
    return result, metrics


def note_goal_region(problem: PlanningProblem, result: PlanResult, supported: bool) -> None:
    """Record in ``result.stats`` where a plan to a goal region ends and how the planner treated the region.

    Grid planners end on the region's cheapest free voxel; the others plan to the
    representative point (``problem.goal_m``: the free region voxel centre nearest the start).
    """
    samples = result.samples if result.samples is not None and len(result.samples) else result.waypoints
    end = np.asarray(samples)[-1]
    result.stats["goal_reached_m"] = [float(v) for v in end]
    if not supported:
        result.stats["goal_region_note"] = (
            "this planner has no goal set: it planned to the goal region's free voxel centre nearest the start "
            f"{tuple(round(float(v), 3) for v in problem.goal_m)}")


def reference_safety(setup: Setup):
    """The default-parameter, unit-amplitude safety field as an exact point function.

    Every planner's risk integral uses it (so the numbers compare), without a grid-sized field.
    """
    from .fields import SafetyFieldParams, safety_at_points

    motion = setup.problem.motion
    return lambda P: safety_at_points(setup.world, SafetyFieldParams(), motion, P)


def reference_field(setup: Setup) -> np.ndarray:
    """The default-parameter, unit-amplitude safety field on the grid (padded float32; for viewers)."""
    from .fields import SafetyFieldParams, safety_field

    return safety_field(setup.world, SafetyFieldParams(), setup.problem.motion).values


def goal_region_json(problem: PlanningProblem, result: PlanResult) -> dict:
    """``goal_region`` (the spec) and ``goal_reached_m`` (where the path ends) of a plan to a region, else {}."""
    if problem.goal_region is None:
        return {}
    return {"goal_region": problem.goal_region.to_spec(), "goal_reached_m": result.stats.get("goal_reached_m")}


def result_json(setup: Setup, result: PlanResult, metrics: dict, with_samples: bool = True) -> dict:
    """The JSON object ``ftastar plan --json`` prints."""
    out = {
        "scenario": setup.scenario.name,
        "planner": result.planner,
        "found": result.found,
        "status": result.status,
        "message": result.message,
        "length_m": metrics["length_m"],
        "expanded_nodes": result.expanded_nodes,
        "search_time_s": result.search_time_s,
        "total_time_s": result.total_time_s,
        **{k: v for k, v in metrics.items() if k != "length_m"},
        "vehicle_radius_m": setup.limits.radius_m,
        "inflation_m": setup.world.inflation_m,
        # the limits the path was built under (a smoothing planner may have slowed down to turn tighter)
        "turning_radius_m": result.stats.get("turning_radius_m", setup.limits.turning_radius_m),
        "pitch_limit_deg": result.stats.get("pitch_limit_deg", float(np.degrees(setup.limits.max_pitch_rad))),
        "planned_speed_m_s": result.stats.get("planned_speed_m_s", setup.limits.cruise_speed_m_s),
        "start": setup.problem.start_m.tolist(),
        "goal": setup.problem.goal_m.tolist(),
        **goal_region_json(setup.problem, result),
        "world_timings_s": setup.timings,
        "stats": {k: v for k, v in result.stats.items() if not k.startswith("_")},
        "waypoints": result.waypoints.tolist(),
    }
    S = np.asarray(result.samples)
    if with_samples:
        out["samples"] = np.round(S, 4).tolist()
        if result.headings_rad is not None and result.pitch_rad is not None and len(S):
            # heading (from +x, counter-clockwise) and pitch (+ climbing) at every sample: Figure 5's profile
            out["samples_heading_deg"] = np.round(np.degrees(result.headings_rad), 3).tolist()
            out["samples_pitch_deg"] = np.round(np.degrees(result.pitch_rad), 3).tolist()
    terrain: Any = setup.world.terrain
    if terrain is not None and result.found:
        rep = terrain.path_report(S)  # altitude and depth over every sample
        rep.pop("samples_latlon", None)  # from the frame below, at the count of `samples` (docs/frames.md)
        out.update(rep)
    out.update(frame_json(setup, result, with_samples))
    return jsonable(out)


def frame_json(setup: Setup, result: PlanResult, with_samples: bool = True) -> dict:
    """The geographic keys of :func:`result_json` (docs/frames.md); ``{}`` without a frame.

    ``frame`` (origin, surface, CRS), ``start_latlon``/``goal_latlon`` (``[lat, lon, depth]``),
    and with the samples: ``samples_latlon`` (``[lat, lon, depth]`` per sample, the count of
    ``samples``) and ``samples_heading_bearing_deg`` (compass bearing from true north); for a found
    path ``path_start_bearing_deg`` / ``path_end_bearing_deg`` and the requested
    ``start_heading_requested_deg`` / ``goal_heading_requested_deg`` (the scenario's, from +x
    counter-clockwise as given; None: free).
    """
    frame = frame_of(setup)
    out: dict[str, Any] = {}
    S = np.asarray(result.samples).reshape(-1, 3)
    if with_samples and result.headings_rad is not None and len(S):
        heading = np.asarray(result.headings_rad)
        if frame is None:
            out["samples_heading_bearing_deg"] = np.round(np.mod(90.0 - np.degrees(heading), 360.0), 3).tolist()
        else:
            out["samples_heading_bearing_deg"] = np.round(frame.compass_bearing_deg(heading, S[:, :2]), 3).tolist()
    if result.found and result.headings_rad is not None and len(S):
        # the path's end headings as bearings, beside the ones the scenario asked for (None: free)
        ends = np.asarray(result.headings_rad, dtype=np.float64)[[0, -1]]
        b = (np.mod(90.0 - np.degrees(ends), 360.0) if frame is None
             else frame.compass_bearing_deg(ends, S[[0, -1], :2]))
        out["path_start_bearing_deg"], out["path_end_bearing_deg"] = round(float(b[0]), 3), round(float(b[1]), 3)
        for which in ("start", "goal"):
            h = getattr(setup.problem, which + "_heading_rad")
            out[which + "_heading_requested_deg"] = None if h is None else round(math.degrees(h), 6)
    if frame is None:
        return out
    out["frame"] = frame.describe()
    for which, p in (("start", setup.problem.start_m), ("goal", setup.problem.goal_m)):
        lat, lon, depth = frame.to_latlon(np.asarray(p, dtype=np.float64))
        out[which + "_latlon"] = [round(float(lat), 9), round(float(lon), 9), round(float(depth), 4)]
    if with_samples and result.found and len(S):
        lat, lon, depth = frame.to_latlon(S)
        out["samples_latlon"] = np.column_stack([np.round(lat, 9), np.round(lon, 9), np.round(depth, 4)]).tolist()
    return out
