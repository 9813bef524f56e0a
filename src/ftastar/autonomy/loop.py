"""The closed loop on a wrong map: fly, ping the truth, fuse into the map, rebuild changed blocks, replan.

The vehicle flies its plan on the 4-DOF model (:func:`~ftastar.vehicle.simulate.simulate_tracking`)
in the scenario's *truth* world. One simulation call flies the current path to its end; the loop
then walks that flight ping by ping (the sonar's period) and, at each ping, casts the beams through
the truth, fuses them into the log-odds map and, when voxels changed, rebuilds the prior world's
affected blocks (the sonar's fan points along the flight path: :func:`_look_pitch`). When the rest
of the path is no longer free in the updated map, the flight is cut
at that ping and the replanner plans from the vehicle's pose (position and heading, the path's first
pose tangent to it); the next simulation call starts from the vehicle's full state there. The loop
is causal: nothing after a ping influences the flight before it.

Collisions are judged against the truth: the hull's bounding sphere (``limits.radius_m``) touching
a real surface (truth clearance of the vehicle's centre below that radius) is a collision.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..formatting import fmt_point, json_float
from .escape import MAX_BACK_OFFS, REASON_BACKED_OFF, ReplanEvent, back_off_and_replan, replan_event

__all__ = ["REASON_BACKED_OFF", "REASON_COLLISION", "REASON_HOLD", "REASON_NO_PATH", "REASON_REPLAN_LIMIT",
           "ReplanEvent", "ReplanFlight", "ReplanSettings", "fly_with_replanning"]

#: Reasons a flight with replanning ends without reaching the goal (besides the tracker's own).
REASON_NO_PATH = "no path in the updated map"
REASON_REPLAN_LIMIT = "replan limit"
REASON_HOLD = "no path in the updated map: holding"
REASON_COLLISION = "collision"


#: What a sensed voxel contributes to the map (``ReplanSettings.sensed_surface``).
SENSED_SURFACES = ("echoes", "voxels")


@dataclass(frozen=True)
class ReplanSettings:
    """How the loop flies.

    Attributes
    ----------
    replan : bool
        Sense and replan (False: fly the prior plan blind, the study's contrast).
    planner : str or None
        Planner of the first plan and of every replan (None: the scenario's).
    params : dict or None
        Its parameters.
    incremental : bool
        D* Lite repairs (True) or a fresh search per replan (False).
    budget_s : float
        Wall-clock budget of one replan, s.
    goal_tolerance_m : float
        Arrival tolerance, m.
    sensor : object
        A :class:`~ftastar.sensing.SonarSpec` (None: the ``fls-default`` preset).
    seed : int
        Seed of the sonar's noise and dropouts.
    max_replans : int
        Stop (reason ``"replan limit"``) after this many replans.
    time_limit_s : float or None
        Flight time cap, s (default 4 x the prior path's time at the planned speed + 120 s, extended
        at every accepted replan to 4 x the new path's time at its speed + 120 s from then).
    dt : float
        Simulation step, s (a ping falls on the nearest step).
    refute_phantoms : bool
        Remove a prior obstacle from the map when the sonar sees through it
        (:class:`~ftastar.autonomy.refute.PhantomRefuter`).
    sensed_surface : str
        What a sensed voxel puts in the map: ``"echoes"`` (a ball of twice the sonar's range
        noise at the mean echo point that landed in it, :class:`~ftastar.sensing.SensedEchoes`;
        D23 (9)) or ``"voxels"`` (the whole voxel cube, :class:`~ftastar.sensing.SensedVoxels`).
    """

    replan: bool = True
    planner: str | None = None
    params: dict | None = None
    incremental: bool = True
    budget_s: float = 1.0
    goal_tolerance_m: float = 2.0
    sensor: Any = None
    seed: int = 0
    max_replans: int = 200
    time_limit_s: float | None = None
    dt: float = 0.05
    refute_phantoms: bool = True
    sensed_surface: str = "echoes"

    def __post_init__(self) -> None:
        if self.sensed_surface not in SENSED_SURFACES:
            raise ValueError(f"sensed_surface: must be one of {', '.join(SENSED_SURFACES)} (got {self.sensed_surface!r})")


@dataclass
class ReplanFlight:
    """A whole flight with sensing and replanning, judged against the truth."""

    reached_goal: bool
    reason: str
    collided: bool
    collision_time_s: float
    collision_point: np.ndarray | None
    min_clearance_flown_m: float
    body_radius_m: float
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    time_to_goal_s: float
    distance_flown_m: float
    energy_j: float
    prior_plan: Any
    events: list[ReplanEvent] = field(default_factory=list)
    pings: int = 0
    sensed_points_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    map_errors: dict | None = None
    sensor: dict | None = None
    replan_enabled: bool = True
    wall_time_s: float = 0.0
    update_time_s: float = 0.0
    refuted: list[dict] = field(default_factory=list)

    @property
    def replans(self) -> int:
        """Number of replans."""
        return len(self.events)

    def replan_times_s(self) -> np.ndarray:
        """Wall-clock time of each replan, s."""
        return np.array([e.replan_time_s for e in self.events], dtype=np.float64)

    def to_dict(self, with_history_samples: bool = False) -> dict:
        """The JSON object of ``ftastar track --replan --json``."""
        rt = self.replan_times_s()

        def pct(q: float) -> float | None:
            return json_float(float(np.percentile(rt, q))) if len(rt) else None

        return {
            "reached_goal": bool(self.reached_goal),
            "reason": self.reason,
            "collided": bool(self.collided),
            "collision_time_s": json_float(self.collision_time_s),
            "collision_point": None if self.collision_point is None else [json_float(v) for v in self.collision_point],
            "min_clearance_flown_m": json_float(self.min_clearance_flown_m),
            "body_radius_m": json_float(self.body_radius_m),
            "replan": bool(self.replan_enabled),
            "replans": self.replans,
            "replan_time_s": {"p50": pct(50), "p95": pct(95), "max": json_float(float(rt.max())) if len(rt) else None},
            "distance_flown_m": json_float(self.distance_flown_m),
            "time_to_goal_s": json_float(self.time_to_goal_s),
            "sim_time_s": json_float(float(self.t[-1]) if len(self.t) else 0.0),
            "energy_j": json_float(self.energy_j),
            "pings": self.pings,
            "sensed_voxels": int(len(self.sensed_points_m)),
            "map_update_time_s": json_float(self.update_time_s),
            "map_errors": self.map_errors,
            "refuted_obstacles": self.refuted,
            "sensor": self.sensor,
            "wall_time_s": json_float(self.wall_time_s),
            "history": [e.to_dict(with_history_samples) for e in self.events],
        }


def _merge(a: Any, b: Any) -> Any:
    """The union box of two map changes (None = no change), as one change for the replanner."""
    if a is None:
        return b
    if b is None:
        return a
    out = {}
    for f in a._fields:
        va, vb = getattr(a, f), getattr(b, f)
        if f.endswith("_lo_vox"):
            out[f] = np.minimum(va, vb)
        elif f.endswith("_hi_vox"):
            out[f] = np.maximum(va, vb)
        elif isinstance(va, (int, float, np.integer, np.floating)) and not isinstance(va, bool):
            out[f] = va + vb
        else:
            out[f] = vb
    return type(a)(**out)


def _remaining(path: np.ndarray, s_cum: np.ndarray, s: float) -> np.ndarray:
    """The rest of ``path`` beyond arc length ``s`` (the guidance's projection of the vehicle), from that point.

    The path ahead is what the map update can invalidate; the vehicle's own offset from it is the
    tracker's (a vehicle a little off the path inside an inflation margin is not a reason to replan).
    """
    s = min(max(s, 0.0), float(s_cum[-1]))
    here = np.array([np.interp(s, s_cum, path[:, a]) for a in range(3)])
    j = int(np.searchsorted(s_cum, s, side="right"))
    return np.vstack([here[None, :], path[j:]])


#: At most this many go-arounds after passing the goal outside its tolerance.
MAX_GO_AROUNDS = 2


def _predicted_contact(world: Any, future_m: np.ndarray, radius_m: float) -> bool:
    """Whether the vehicle's predicted flight (the rest of the simulated piece) touches an obstacle of the map.

    The path ahead can be free while the vehicle cannot follow it (a grid path climbing faster than
    the vehicle can); the simulation already holds the flight the vehicle would make, so the map is
    asked about that too: hull sphere against the map's un-inflated surfaces.
    """
    P = np.ascontiguousarray(future_m[::4])
    return bool(len(P)) and bool(np.min(world.clearance(P)) < radius_m)


def contact_horizon_m(setup: Any) -> float:
    """How far ahead (metres flown) a predicted contact is acted on: ``CONTACT_HORIZON_TURNING_RADII`` turning radii.

    A contact the simulation predicts farther along (the vehicle cutting a corner at the final
    approach, say) is not a reason to back off now: the vehicle flies on, the loop checks the
    prediction at every ping, and replans when the contact comes within this distance, from a
    nearer pose and with the map it has sensed by then.
    """
    return CONTACT_HORIZON_TURNING_RADII * float(setup.limits.turning_radius_m)


#: A predicted contact within this many turning radii (at cruise) of flight is acted on (:func:`contact_horizon_m`).
CONTACT_HORIZON_TURNING_RADII = 3.0


def _within(flown_m: np.ndarray, i: int, horizon_m: float) -> int:
    """The end index of the flight from sample ``i`` on over ``horizon_m`` metres (``flown_m``: cumulative)."""
    return int(np.searchsorted(flown_m, flown_m[i] + horizon_m, side="right"))


def _look_pitch(path: np.ndarray, s_cum: np.ndarray, s_ahead: float, here: np.ndarray) -> float:
    """Elevation (rad, + up) of the guidance's look-ahead point seen from the vehicle: where the sonar points.

    The 4-DOF model keeps the hull level (pitch is not a state); a real vehicle pitches to climb or
    dive, and its forward-looking sonar with it. Pointing the fan's centre at the look-ahead point
    of the path is that attitude, so a climb is sensed before it is flown.
    """
    s = min(max(s_ahead, 0.0), float(s_cum[-1]))
    ahead = np.array([np.interp(s, s_cum, path[:, a]) for a in range(3)])
    d = ahead - here
    horiz = math.hypot(float(d[0]), float(d[1]))
    return math.atan2(float(d[2]), horiz) if horiz > 1e-9 or abs(d[2]) > 1e-9 else 0.0


def fly_with_replanning(setup: Any, truth: Any, settings: ReplanSettings | None = None,
                        progress: Callable[[float, str], None] | None = None) -> ReplanFlight:
    """Plan on the prior map, then fly in the truth with sensing and (optionally) replanning.

    Parameters
    ----------
    setup : pipeline.Setup
        The prepared scenario; ``setup.world`` is the vehicle's map (prior) and is updated in place.
    truth : World
        The real world on the same grid (``ftastar.world.truth.build_truth_world``), inflation 0.
    settings : ReplanSettings, optional
    progress : callable, optional
        ``progress(sim_time_s, note)`` after every flown piece.

    Returns
    -------
    ReplanFlight
    """
    from ..pipeline import run as run_planner
    from ..sensing import LogOddsMap, SensedEchoes, SensedVoxels, Sonar, sensor_spec
    from ..vehicle.guidance import ControllerGains
    from ..vehicle.loop import prepare_path
    from ..vehicle.report import controller_settings_of
    from ..vehicle.simulate import simulate_tracking
    from ..world.store import build_block_occupancy
    from ..world.truth import prior_raw_world
    from ..world.update import apply_map_change
    from .refute import PhantomRefuter

    st = settings or ReplanSettings()
    wall0 = time.perf_counter()
    world = setup.world
    grid = world.grid
    spec = sensor_spec("fls-default" if st.sensor is None else st.sensor)
    first, _metrics = run_planner(setup, st.planner, st.params)
    radius = float(setup.limits.radius_m)
    flight_base: dict[str, Any] = dict(body_radius_m=radius, prior_plan=first, sensor=spec.model_dump(),
                                       replan_enabled=st.replan)
    if not first.found:
        return ReplanFlight(False, "no path", False, math.nan, None, math.nan, t=np.zeros(0), eta=np.zeros((0, 4)),
                            nu=np.zeros((0, 4)), time_to_goal_s=math.nan, distance_flown_m=0.0, energy_j=0.0,
                            wall_time_s=time.perf_counter() - wall0, **flight_base)
    speed = first.stats.get("planned_speed_m_s") or setup.limits.cruise_speed_m_s
    controller = controller_settings_of(setup.scenario.vehicle)

    def gains_for(result: Any) -> Any:  # flown at the speed the path was planned for (a slower profile turns tighter)
        return ControllerGains.from_settings(setup.vehicle, controller, speed_m_s=result.stats.get("planned_speed_m_s"))

    gains = gains_for(first)
    samples0 = np.asarray(first.samples, dtype=np.float64)
    length0 = float(np.sum(np.linalg.norm(np.diff(samples0, axis=0), axis=1)))
    deadline = st.time_limit_s if st.time_limit_s is not None else 4.0 * length0 / float(speed) + 120.0

    def extended(deadline: float, t_now: float, result: Any) -> float:
        """The default time cap, extended so an accepted replan gets 4 x its own time (+120 s) from now."""
        if st.time_limit_s is not None:
            return deadline
        v = float(result.stats.get("planned_speed_m_s") or setup.limits.cruise_speed_m_s)
        P = np.asarray(result.samples, dtype=np.float64)
        return max(deadline, t_now + 4.0 * float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1))) / v + 120.0)

    sonar = Sonar(spec, seed=st.seed)
    lmap = LogOddsMap(grid)
    # sensed voxels inside the prior's own (raw) obstacles and seabed are known already: leaving them
    # out keeps the sensed obstacle small (a sensed seabed is most of what a sonar sees)
    known_world = prior_raw_world(setup.scenario) if st.replan else None
    known = known_world.occupancy if known_world is not None else None
    cloud_at = len(world.obstacles)
    # the chart's obstacles are refuted by free-space evidence deep inside them (autonomy/refute.py)
    refuter = (PhantomRefuter(grid, known_world.obstacles, range_noise_m=float(spec.range_noise_m))
               if known_world is not None and st.refute_phantoms and len(known_world.obstacles) == cloud_at else None)
    refuted: list[dict] = []
    replanner = None
    if st.replan:
        from ..planners.replan import Replanner

        world.obstacles.append(SensedVoxels.from_voxels(grid, np.zeros((0, 3), dtype=np.int64)))

        replanner = Replanner(setup, planner=first.planner, params=st.params, incremental=st.incremental,
                              budget_s=st.budget_s)
        # the replanner's first search (D* Lite's initial plan from the start) and its compiled
        # kernels belong to the pre-dive set-up, not to a replan
        d0 = samples0[min(1, len(samples0) - 1)] - samples0[0]
        replanner.replan(samples0[0].copy(), float(math.atan2(d0[1], d0[0])))

    path = samples0
    state = None
    free_start = setup.problem.start_heading_rad is None
    horizon = contact_horizon_m(setup)
    t_abs = 0.0
    next_ping = 0.0
    pings = 0
    update_s = 0.0
    pending = None
    events: list[ReplanEvent] = []
    go_arounds = 0
    back_offs = 0
    pieces_t: list[np.ndarray] = []
    pieces_x: list[np.ndarray] = []
    energy = 0.0
    reached, reason, t_goal = False, "timeout", math.nan
    while True:
        limit = max(deadline - t_abs, st.dt)
        tr = simulate_tracking(setup.vehicle, path, gains=gains, goal_tolerance_m=st.goal_tolerance_m,
                               initial_state=state, time_limit_s=limit, current=setup.current, t0_s=t_abs,
                               dt=st.dt)
        _, s_cum, _, _ = prepare_path(path)
        T = tr.t
        flown_m = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tr.eta[:, :3], axis=0), axis=1))])
        cut = None
        stop_reason = None
        backed = None
        if events and _predicted_contact(world, tr.eta[:_within(flown_m, 0, horizon), :3], radius):
            # the new path is free, but the vehicle cannot fly it clear of what it knows (a grid path
            # climbing faster than the vehicle can): back off and replan, or stop here rather than fly into it
            cut = 0
            if replanner is not None and back_offs < MAX_BACK_OFFS:
                backed = back_off_and_replan(setup, world, gains, replanner, events,
                                              np.concatenate([tr.eta[0], tr.nu[0]]), t_abs + float(T[0]), pending, st)
                pending = None
            if backed is not None:
                back_offs += 1
            if backed is not None and backed.result.found:
                path = np.asarray(backed.result.samples, dtype=np.float64)
                gains = gains_for(backed.result)
                deadline = extended(deadline, t_abs + float(T[0]) + float(backed.t[-1]), backed.result)
                state = backed.states[-1].copy()
            else:  # (after a back-off, from where it stopped)
                where = tr.eta[0, :3] if backed is None else backed.states[-1, :3]
                stop_reason = f"{REASON_HOLD} at {fmt_point(where)}: the replanned path cannot be flown clear of the map"
        if st.replan and cut is None:
            while next_ping <= t_abs + T[-1] + 1e-9:
                i = min(max(int(round((next_ping - t_abs) / st.dt)), 0), len(T) - 1)
                pose = tr.eta[i]
                next_ping += sonar.period_s
                pings += 1
                pitch = _look_pitch(path, s_cum, float(tr.progress_m[i]) + gains.lookahead_m, pose[:3])
                delta = lmap.integrate(sonar.ping(truth.occupancy, pose[:3], float(pose[3]), pitch))
                gone = refuter.observe(delta.cleared) if refuter is not None else []
                ahead = tr.eta[i:_within(flown_m, i, horizon), :3]
                if len(delta.occupied) == 0 and len(delta.freed) == 0 and not gone:
                    # nothing new; but a contact predicted farther ahead when this piece began may have
                    # come within the horizon
                    if not _predicted_contact(world, ahead, radius):
                        continue
                    why = "predicted contact ahead"
                else:
                    t_up = time.perf_counter()
                    lo_m, hi_m = delta.lo_m, delta.hi_m
                    if gone:  # phantoms of the chart: out of the map, and what the sonar saw there counts as sensed
                        assert refuter is not None and known_world is not None
                        for k in gone:
                            a, b = world.obstacles[k].aabb()
                            lo_m, hi_m = np.minimum(lo_m, a), np.maximum(hi_m, b)
                            world.obstacles[k] = SensedVoxels.from_voxels(grid, np.zeros((0, 3), dtype=np.int64))
                            refuted.append({"index": int(k), "t_s": json_float(t_abs + float(T[i])),
                                            "aabb_m": [[json_float(x) for x in a], [json_float(x) for x in b]]})
                        known = build_block_occupancy(grid, refuter.remaining(), 0.0, known_world.terrain, 0.0)
                    world.obstacles[cloud_at] = (
                        SensedEchoes.from_map(lmap, 2.0 * float(spec.range_noise_m), exclude=known)
                        if st.sensed_surface == "echoes"
                        else SensedVoxels.from_voxels(grid, lmap.occupied_voxels(), exclude=known))
                    pending = _merge(pending, apply_map_change(world, lo_m, hi_m))
                    update_s += time.perf_counter() - t_up
                    if world.polyline_free(_remaining(path, s_cum, float(tr.progress_m[i]))) and \
                            not _predicted_contact(world, ahead, radius):
                        continue
                    why = "path blocked in the updated map"
                if len(events) >= st.max_replans:
                    cut, stop_reason = i, REASON_REPLAN_LIMIT
                    break
                assert replanner is not None
                # before departure (the first ping, nothing flown yet) a vehicle whose start heading the
                # scenario leaves free can still leave in any direction: the first plan's heading was
                # only the prior map's choice
                at_start = free_start and t_abs == 0.0 and i == 0
                res = replan_event(replanner, events, t_abs + float(T[i]), pose, pending, st.budget_s, why,
                                   heading_free=at_start)
                pending = None
                cut = i
                if not res.found and not at_start and back_offs < MAX_BACK_OFFS:
                    backed = back_off_and_replan(setup, world, gains, replanner, events,
                                                  np.concatenate([tr.eta[i], tr.nu[i]]), t_abs + float(T[i]), None, st)
                    if backed is not None:
                        back_offs += 1
                        res = backed.result
                if not res.found:
                    stop_reason = f"{REASON_NO_PATH}: {res.message}" if res.message else REASON_NO_PATH
                    break
                path = np.asarray(res.samples, dtype=np.float64)
                gains = gains_for(res)
                deadline = extended(deadline, t_abs + float(T[i]) + (float(backed.t[-1]) if backed else 0.0), res)
                state = None if at_start else np.concatenate([tr.eta[i], tr.nu[i]])
                if backed is not None:
                    state = backed.states[-1].copy()
                break
        if cut is None and replanner is not None and tr.reason == "missed goal" and go_arounds < MAX_GO_AROUNDS \
                and len(events) < st.max_replans:
            # passed the goal outside the tolerance (a tight final approach): come round again from here
            go_arounds += 1
            i = len(T) - 1
            res = replan_event(replanner, events, t_abs + float(T[i]), tr.eta[i], pending, st.budget_s,
                                "missed the goal: go around")
            pending = None
            if res.found:
                cut = i
                path = np.asarray(res.samples, dtype=np.float64)
                gains = gains_for(res)
                deadline = extended(deadline, t_abs + float(T[i]), res)
                state = np.concatenate([tr.eta[i], tr.nu[i]])
        end = len(T) if cut is None else cut + 1
        pieces_t.append(t_abs + T[:end])
        pieces_x.append(np.hstack([tr.eta[:end], tr.nu[:end]]))
        if cut is None:
            energy += float(tr.energy_j)
            reached = bool(tr.reached_goal)
            reason = str(tr.reason) if tr.reason else ("reached goal" if reached else "failed")
            t_goal = t_abs + float(tr.time_to_goal_s) if reached else math.nan
            break
        energy += float(tr.energy_j) * (float(T[cut]) / max(float(T[-1]), 1e-12))  # the flown share
        t_abs += float(T[cut])
        if backed is not None:  # the back-off flown before the replan (its first sample is the cut's)
            pieces_t.append(t_abs + backed.t[1:])
            pieces_x.append(backed.states[1:])
            energy += backed.energy_j
            t_abs += float(backed.t[-1])
            next_ping = max(next_ping, t_abs)  # the sonar looks ahead again from where the vehicle stopped
        if progress is not None:
            progress(t_abs, f"replan {len(events)}")
        if stop_reason is not None:
            reason = stop_reason
            break
        if t_abs >= deadline:
            reason = "timeout"
            break

    t = np.concatenate(pieces_t)
    X = np.vstack(pieces_x)
    # consecutive pieces share the cut sample: keep the first copy
    keep = np.concatenate([[True], np.diff(t) > 1e-12])
    t, X = t[keep], X[keep]
    pos = np.ascontiguousarray(X[:, :3])
    clear = truth.clearance(pos)
    hit = np.flatnonzero(clear < radius)
    collided = len(hit) > 0
    flown = float(np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1))) if len(pos) > 1 else 0.0
    if collided:
        reached, reason, t_goal = False, REASON_COLLISION, math.nan
    return ReplanFlight(
        reached_goal=reached, reason=reason, collided=collided,
        collision_time_s=float(t[hit[0]]) if collided else math.nan,
        collision_point=pos[hit[0]].copy() if collided else None,
        min_clearance_flown_m=float(np.min(clear)) if len(clear) else math.nan,
        t=t, eta=X[:, :4], nu=X[:, 4:], time_to_goal_s=t_goal, distance_flown_m=flown, energy_j=energy,
        events=events, pings=pings, sensed_points_m=lmap.occupied_points_m(), refuted=refuted,
        wall_time_s=time.perf_counter() - wall0, update_time_s=update_s, **flight_base)
