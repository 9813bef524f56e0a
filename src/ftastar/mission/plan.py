"""Planning a whole mission: transits with the chosen planner, survey lines split around obstacles, loiters, surfacing.

Every leg starts from the pose the previous one ended in (position and heading):
transits are planned from that pose (``PlanningProblem.start_heading_rad`` = the
last heading; honoured by the planners that support start headings), survey lines
are checked against the map with the exact traversal (``World.polyline_free``) and
split around what blocks them (``blocked: detour`` plans around the blocked part
and rejoins the line; ``skip`` drops the line and reports it), turns between lines
are planar Dubins paths at the vehicle's planning radius (a turn that would hit
something is replaced by a planned transit).  See docs/missions.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..currents.travel import SpeedPlan, path_travel
from ..errors import InputError
from ..path.polyline import headings_and_pitch, polyline_length, resample_polyline
from ..planners import make_planner
from ..world.goal_region import representative_point
from .joins import heading_join
from .result import LegResult, MissionResult
from .schema import GotoLeg, LoiterLeg, MissionSpec, SurfaceLeg, SurveyLeg
from .setup import MissionSetup, prepare_mission
from .survey import (
    angle_of_bearing_rad,
    bearing_of_angle_deg,
    coverage_fraction,
    lawnmower_lines,
    line_order,
    min_width_direction,
    turn_samples,
)

__all__ = ["plan_mission", "plan_prepared"]

STEP_M = 0.5


@dataclass
class _Piece:
    samples: np.ndarray
    speed_m_s: float
    hold_s: float = 0.0


@dataclass
class _Row:
    leg: LegResult
    pieces: list[_Piece] = field(default_factory=list)


class _Planner:
    """The mission's planner, the pose the vehicle is in, and the rows planned so far."""

    def __init__(self, ms: MissionSetup):
        self.ms = ms
        self.world = ms.world
        self.limits = ms.setup.limits
        self.planner = make_planner(ms.planner_name, **ms.planner_params)
        self.pos = ms.start_m.copy()
        self.heading: float | None = ms.start_heading_rad
        self.rows: list[_Row] = []
        #: make planned transits tangent to the headings they leave from / arrive with (mission.joins)
        self.joins = bool(ms.mission.heading_joins)

    # ---------------------------------------------------------------- pieces
    def new_row(self, name: str, kind: str, speed: float) -> _Row:
        row = _Row(LegResult(len(self.rows), name, kind, speed_m_s=speed))
        self.rows.append(row)
        return row

    def add(self, row: _Row, samples: np.ndarray, speed: float, headings: np.ndarray | None = None,
            hold_s: float = 0.0) -> None:
        """Append a piece; the pose becomes its end (``headings``: the piece's own tangents, else its chords')."""
        S = np.atleast_2d(np.asarray(samples, np.float64))
        if len(S) == 0:
            return
        row.pieces.append(_Piece(S, speed, hold_s))
        self.pos = S[-1].copy()
        if headings is not None and len(headings) == len(S):
            self.heading = float(headings[-1])
        elif len(S) >= 2:
            h, _ = headings_and_pitch(S)
            self.heading = float(h[-1])

    def transit(self, row: _Row, goal: np.ndarray, speed: float, goal_heading: float | None = None,
                region: Any = None) -> bool:
        """Plan from the current pose to ``goal`` (or into ``region``, a GoalRegion); False (row marked
        ``no_path``) when the planner finds none."""
        if np.linalg.norm(goal - self.pos) < 1e-6 or (region is not None and bool(region.contains(self.pos[None])[0])):
            return True
        setup = self.ms.setup
        # with heading joins the ends are bent onto the headings afterwards, by collision-checked Dubins curves
        # (mission/joins.py); asking the planner's smoother for them too gives tight S-turns the vehicle
        # cannot hold (measured on the harbour survey: 10.7 m cross-track into the wreck's zone, against 3.7 m)
        ask_start, ask_goal = (None, None) if self.joins else (self.heading, goal_heading)
        problem = replace(setup.problem, start_m=self.pos.copy(), goal_m=np.asarray(goal, np.float64).copy(),
                          start_heading_rad=ask_start, goal_heading_rad=ask_goal)
        problem.goal_region = region
        res = self.planner.plan(problem)
        stats = row.leg.details.setdefault("planner_runs", [])
        stats.append({"status": res.status, "expanded_nodes": res.expanded_nodes,
                      "total_time_s": res.total_time_s})
        if not res.found and self.heading is not None:
            # no room to leave along the current heading (a detour starting next to what blocks the line):
            # plan with a free start heading, and report the heading change
            res = self.planner.plan(replace(problem, start_heading_rad=None))
            stats.append({"status": res.status, "expanded_nodes": res.expanded_nodes,
                          "total_time_s": res.total_time_s, "start_heading": "free"})
        if not res.found:
            row.leg.status = "no_path"
            row.leg.message = (f"no path from {np.round(self.pos, 2).tolist()} to {np.round(goal, 2).tolist()}: "
                               f"{res.status} {res.message}").strip()
            return False
        S = np.asarray(res.samples)
        H = res.headings_rad if res.headings_rad is not None else headings_and_pitch(S)[0]
        end_heading = float(H[-1]) if len(H) else self.heading
        if self.joins and len(S) >= 3:
            S, info = heading_join(self.world, S, H, self.heading, goal_heading, self.limits.turning_radius_m,
                                   self.limits.max_pitch_rad)
            for k, v in info.items():
                row.leg.details.setdefault(k, []).append(v)
            if "end_joined_m" in info and goal_heading is not None:
                end_heading = goal_heading
            if info:
                H = headings_and_pitch(S)[0]
                if "start_joined_m" in info and self.heading is not None:
                    H[0] = self.heading
        if self.heading is not None and len(S) >= 2:
            # the path's tangent at its first sample (the planner's, or the join's: the start heading itself)
            jump = abs(math.degrees(math.remainder(float(H[0]) - self.heading, 2 * math.pi)))
            prev = row.leg.heading_jump_deg
            row.leg.heading_jump_deg = jump if prev is None else max(prev, jump)
        H = np.asarray(H, np.float64).copy()
        H[-1] = end_heading if end_heading is not None else H[-1]
        self.add(row, S, speed, H)
        return True

    # ---------------------------------------------------------------- legs
    def speed_of(self, leg: Any, i: int) -> float:
        cruise = self.limits.cruise_speed_m_s
        v = cruise if leg.speed_m_s is None else float(leg.speed_m_s)
        if v > cruise * (1 + 1e-9):
            raise InputError(f"legs[{i}].speed_m_s", f"{v:g} m/s is above the cruise speed {cruise:.3g} m/s the paths are "
                                                      "planned for (turning radius, climb limit); give at most that")
        return v

    def goto(self, leg: GotoLeg, i: int) -> None:
        row = self.new_row(leg.name or f"goto {i}", "goto", self.speed_of(leg, i))
        if leg.region is not None:
            region = goal_region_in(self.world, leg.region, f"legs[{i}].region")
            goal = representative_point(self.world, region, self.pos)
            self.transit(row, goal, row.leg.speed_m_s, region=region)
            return
        goal = self.ms.resolve(leg, f"legs[{i}]")
        self.transit(row, goal, row.leg.speed_m_s)

    def loiter(self, leg: LoiterLeg, i: int) -> None:
        v = self.speed_of(leg, i)
        if leg.has_point():
            p = self.ms.resolve(leg, f"legs[{i}]")
            if np.linalg.norm(p - self.pos) > 1e-6:
                t = self.new_row(f"to {leg.name or f'loiter {i}'}", "transit", v)
                if not self.transit(t, p, v):
                    self.new_row(leg.name or f"loiter {i}", "loiter", v).leg.status = "no_path"
                    return
        row = self.new_row(leg.name or f"loiter {i}", "loiter", v)
        row.leg.details["mode"] = leg.mode
        if leg.mode == "hold":
            self.add(row, np.vstack([self.pos, self.pos]), 0.0, hold_s=float(leg.duration_s))
            return
        rho = self.limits.turning_radius_m
        h = 0.0 if self.heading is None else self.heading
        L = v * float(leg.duration_s)
        s = np.linspace(0.0, L, max(2, math.ceil(L / STEP_M) + 1))
        for side in (1.0, -1.0):  # left-hand circle first, else right-hand
            c = self.pos[:2] + side * rho * np.array([-math.sin(h), math.cos(h)])
            phi = (h - side * math.pi / 2) + side * s / rho
            C = np.column_stack([c[0] + rho * np.cos(phi), c[1] + rho * np.sin(phi), np.full(len(s), self.pos[2])])
            if self.world.polyline_free(C):
                row.leg.details.update({"circle_centre_m": c.tolist(), "radius_m": rho, "laps": L / (2 * math.pi * rho),
                                        "direction": "anticlockwise" if side > 0 else "clockwise"})
                self.add(row, C, v)
                return
        row.leg.status = "no_path"
        row.leg.message = f"no room for a loiter circle of radius {rho:.1f} m at {np.round(self.pos, 2).tolist()}"

    def surface(self, leg: SurfaceLeg, i: int) -> None:
        v = self.speed_of(leg, i)
        row = self.new_row(leg.name or f"surface {i}", "surface", v)
        g = self.world.grid
        res = float(np.max(g.resolution))
        top = min(self.ms.surface_z_m, float(g.upper_m[2])) - 0.5 * res
        h = 0.0 if self.heading is None else self.heading
        run_per_m = 1.0 / math.tan(max(self.limits.max_pitch_rad, 1e-3))
        target = None
        z = top
        while z > self.pos[2]:
            dz = z - self.pos[2]
            q = self.pos + np.array([math.cos(h) * dz * run_per_m, math.sin(h) * dz * run_per_m, dz])
            if bool(self.world.grid.contains(q[None])[0]) and bool(self.world.is_free(q[None])[0]):
                target = q
                break
            z -= res
        row.leg.details["surface_z_m"] = self.ms.surface_z_m
        if target is None:
            row.leg.message = "already at the shallowest free depth"
            return
        row.leg.details["final_depth_m"] = self.ms.surface_z_m - float(target[2])
        line = resample_polyline(np.vstack([self.pos, target]), STEP_M)
        if self.world.polyline_free(line):
            self.add(row, line, v)
        else:
            self.transit(row, target, v)

    def survey_polygon(self, leg: SurveyLeg, i: int) -> Any:
        """The survey polygon in local metres; InputError unless it lies inside the world."""
        import shapely

        fld = f"legs[{i}]"
        if leg.polygon_latlon is not None:
            if self.ms.frame is None:
                from ..world.frames import NO_FRAME_HINT

                raise InputError(f"{fld}.polygon_latlon", f"lat/lon needs a geographic frame: {NO_FRAME_HINT}")
            ll = np.asarray(leg.polygon_latlon, np.float64)
            xy = np.atleast_2d(self.ms.frame.from_latlon(ll[:, 0], ll[:, 1], 0.0))[:, :2]
            pfld = f"{fld}.polygon_latlon"
        else:
            xy, pfld = np.asarray(leg.polygon_xy, np.float64), f"{fld}.polygon_xy"
        poly = shapely.Polygon(xy)
        g = self.world.grid
        box = shapely.box(g.origin[0], g.origin[1], g.upper_m[0], g.upper_m[1])
        if not box.contains(poly):
            what = "the terrain" if self.world.terrain is not None else "the world"
            out = 100.0 * (1.0 - poly.intersection(box).area / poly.area)
            raise InputError(pfld, f"the survey polygon reaches outside {what} ({out:.0f} % of its area; the world spans "
                                   f"x {g.origin[0]:g}..{g.upper_m[0]:g} m, y {g.origin[1]:g}..{g.upper_m[1]:g} m)")
        return poly

    def check(self, leg: Any, i: int) -> None:
        """Raise InputError now for a bad point, polygon or speed of leg ``i`` (before anything is planned)."""
        self.speed_of(leg, i)
        if isinstance(leg, (GotoLeg, LoiterLeg)) and leg.has_point():
            self.ms.resolve(leg, f"legs[{i}]")
        elif isinstance(leg, SurveyLeg):
            self.survey_polygon(leg, i)
            self._height_fn(leg, f"legs[{i}]")

    def survey(self, leg: SurveyLeg, i: int) -> None:
        fld = f"legs[{i}]"
        v = self.speed_of(leg, i)
        name = leg.name or f"survey {i}"
        poly = self.survey_polygon(leg, i)
        if leg.line_heading_deg == "auto":
            theta, _ = min_width_direction(poly)
        else:
            theta = angle_of_bearing_rad(float(leg.line_heading_deg)) % math.pi
        lines = lawnmower_lines(poly, float(leg.line_spacing_m), theta)
        rho = self.limits.turning_radius_m
        order = line_order(len(lines), float(leg.line_spacing_m), rho, leg.turn)
        lines = [lines[k] for k in order]
        if len(lines) > 1 and (np.linalg.norm(lines[-1].start[:2] - self.pos[:2]) <
                               np.linalg.norm(lines[0].start[:2] - self.pos[:2])):
            lines = lines[::-1]
        details: dict[str, Any] = {"polygon_xy": np.asarray(poly.exterior.coords)[:-1].tolist(),
                                   "line_bearing_deg": bearing_of_angle_deg(theta) % 180.0, "lines": len(lines),
                   "line_spacing_m": float(leg.line_spacing_m), "turn": leg.turn, "turn_radius_m": rho,
                   "coverage": coverage_fraction(poly, lines, float(leg.line_spacing_m)),
                   "line_order": [ln.index for ln in lines], "skipped_lines": [], "detours": 0, "planned_turns": 0,
                   "blocked_length_m": 0.0}
        z_of = self._height_fn(leg, fld)
        row: _Row | None = None
        for ln in lines:
            here = self.pos[:2]
            if np.linalg.norm(ln.end[:2] - here) < np.linalg.norm(ln.start[:2] - here):
                ln = ln.reversed()
            P = self._line_points(ln, z_of)
            runs = self._free_runs(P, margin_m=rho)
            blocked = float(polyline_length(P) - sum(polyline_length(r) for r in runs))
            if (blocked > 1e-6 and leg.blocked == "skip") or not runs:
                details["skipped_lines"].append(ln.index)
                details["blocked_length_m"] += float(polyline_length(P))
                continue
            details["blocked_length_m"] += blocked
            for r_i, run in enumerate(runs):
                if row is None:  # the transit from the previous leg to the first line
                    t = self.new_row(f"to {name}", "transit", v)
                    ok = self.transit(t, run[0], v, self._dir(run))
                    row = self.new_row(name, "survey", v)
                    row.leg.details = details
                    if not ok:
                        row.leg.status = "no_path"
                        return
                elif np.linalg.norm(run[0] - self.pos) > 1e-6:
                    if r_i == 0 and self.heading is not None:
                        turn = turn_samples(self.pos, self.heading, run[0], self._dir(run), rho, STEP_M)
                        if self.world.polyline_free(turn):
                            self.add(row, turn, v)
                        else:
                            details["planned_turns"] += 1
                            if not self.transit(row, run[0], v, self._dir(run)):
                                return
                    else:
                        details["detours"] += 1
                        if not self.transit(row, run[0], v, self._dir(run)):
                            return
                self.add(row, run, v)
        if row is None:
            row = self.new_row(name, "survey", v)
            row.leg.details = details
            row.leg.status = "no_path"
            row.leg.message = "every survey line is blocked"
        elif details["skipped_lines"] or details["blocked_length_m"] > 0:
            row.leg.status = "partial"
            row.leg.message = (f"{len(details['skipped_lines'])} line(s) skipped, {details['detours']} detour(s), "
                               f"{details['blocked_length_m']:.1f} m of line blocked")

    # ---------------------------------------------------------------- survey helpers
    @staticmethod
    def _dir(run: np.ndarray) -> float:
        d = run[-1] - run[0]
        return math.atan2(d[1], d[0])

    def _height_fn(self, leg: SurveyLeg, fld: str):
        if leg.depth_m is not None:
            z = self.ms.surface_z_m - float(leg.depth_m)
            return lambda xy: np.full(len(xy), z)
        terrain = self.world.terrain
        if terrain is None:
            raise InputError(f"{fld}.altitude_m", "needs a seabed: the world has no terrain; give depth_m instead")
        assert leg.altitude_m is not None  # depth_m or altitude_m, checked by the schema
        alt = float(leg.altitude_m)
        return lambda xy: np.asarray(terrain.bathy.reference(xy[:, 0], xy[:, 1]), np.float64) + alt

    @staticmethod
    def _line_points(ln: Any, z_of) -> np.ndarray:
        parts = []
        for p in ln.pieces:
            n = max(2, math.ceil(np.linalg.norm(p[1] - p[0]) / STEP_M) + 1)
            f = np.linspace(0.0, 1.0, n)[:, None]
            parts.append(p[0] + f * (p[1] - p[0]))
        xy = np.vstack(parts)
        return np.column_stack([xy, z_of(xy)])

    def _free_runs(self, P: np.ndarray, margin_m: float = 0.0, min_len_m: float = 1.0) -> list[np.ndarray]:
        """The stretches of a sampled line whose samples and segments are free.

        A stretch next to a blocked part is shortened by ``margin_m`` on that side (room to
        turn away before it and back after it); stretches shorter than ``min_len_m`` are dropped.
        """
        from ..world.validity import segments_free

        ok = self.world.is_free(P)
        seg = np.asarray(segments_free(self.world.occupancy, np.ascontiguousarray(P[:-1]), np.ascontiguousarray(P[1:])),
                         bool) if len(P) > 1 else np.zeros(0, bool)
        spans, cur = [], [0] if ok[0] else []
        for j in range(1, len(P)):
            if cur and seg[j - 1] and ok[j]:
                cur.append(j)
                continue
            if len(cur) > 1:
                spans.append((cur[0], cur[-1]))
            cur = [j] if ok[j] else []
        if len(cur) > 1:
            spans.append((cur[0], cur[-1]))
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
        runs = []
        for a, b in spans:
            lo = s[a] + (margin_m if a > 0 else 0.0)
            hi = s[b] - (margin_m if b < len(P) - 1 else 0.0)
            if hi - lo < min_len_m:
                continue
            keep = (s > lo) & (s < hi)
            ends = [np.array([np.interp(lo, s, P[:, k]) for k in range(3)]),
                    np.array([np.interp(hi, s, P[:, k]) for k in range(3)])]
            runs.append(np.vstack([ends[0], P[keep], ends[1]]))
        return runs

    # ---------------------------------------------------------------- result
    def result(self, t_plan: float) -> MissionResult:
        clearance = self.world.clearance
        S: list[np.ndarray] = []
        leg_i: list[np.ndarray] = []
        wp: list[np.ndarray] = []
        spd: list[np.ndarray] = []
        t: list[np.ndarray] = []
        t_now = 0.0
        power = self.ms.setup.vehicle.power_w
        current = self.ms.setup.current
        for row in self.rows:
            L, T = 0.0, 0.0
            mins = []
            for pc in row.pieces:
                P = pc.samples
                if S and np.allclose(P[0], S[-1][-1]) and pc.hold_s == 0.0:
                    P = P[1:]
                    prev = S[-1][-1]
                else:
                    prev = P[0]
                if len(P) == 0:
                    continue
                d = np.linalg.norm(np.diff(np.vstack([prev, P]), axis=0), axis=1)
                dt = d / pc.speed_m_s if pc.speed_m_s > 0 else np.zeros_like(d)
                e_piece = float(power(pc.speed_m_s)) * float(dt.sum())
                if current is not None and pc.speed_m_s > 0 and len(P) >= 1 and d.sum() > 0:
                    # in a current: the same through-water speed, time and energy from the piecewise evaluator
                    sp = SpeedPlan(np.array([pc.speed_m_s]), np.atleast_1d(np.asarray(power(pc.speed_m_s), float)))
                    est = path_travel(np.vstack([prev, P]), current, sp,
                                      t0_s=t_now)
                    if est.feasible and est.segment_time_s is not None and len(est.segment_time_s) == len(dt):
                        dt = np.asarray(est.segment_time_s, np.float64)
                        e_piece = float(est.energy_j)
                    else:
                        row.leg.details["current_infeasible"] = True
                if pc.hold_s:
                    dt[-1] += pc.hold_s
                    e_piece += float(power(0.0)) * pc.hold_s
                tt = t_now + np.cumsum(dt)
                t_now = float(tt[-1])
                L += float(d.sum())
                T += float(dt.sum())
                mins.append(float(np.min(clearance(pc.samples))))
                flags = np.zeros(len(P), bool)
                flags[-1] = True
                if P is pc.samples:
                    flags[0] = True
                S.append(P)
                leg_i.append(np.full(len(P), row.leg.index))
                wp.append(flags)
                spd.append(np.full(len(P), pc.speed_m_s))
                t.append(tt)
                row.leg.energy_j += e_piece
            row.leg.length_m, row.leg.time_s = L, T
            if mins:
                row.leg.min_clearance_m = min(mins)
        samples = _cat(S, (0, 3))
        if len(samples):
            wp[0][0] = True
        return MissionResult(self.ms.mission.name, self.ms.planner_name, [r.leg for r in self.rows], samples,
                             _cat(leg_i, 0).astype(np.int64), _cat(wp, 0).astype(bool), _cat(spd, 0), _cat(t, 0),
                             self.ms.setup, self.ms.frame, t_plan)


def _cat(parts: list, shape: Any) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(shape)


def plan_prepared(ms: MissionSetup) -> MissionResult:
    """Plan every leg of a prepared mission (see :func:`plan_mission`)."""
    t0 = time.perf_counter()
    pl = _Planner(ms)
    for i, leg in enumerate(ms.mission.legs):
        pl.check(leg, i)
    for i, leg in enumerate(ms.mission.legs):
        if isinstance(leg, GotoLeg):
            pl.goto(leg, i)
        elif isinstance(leg, SurveyLeg):
            pl.survey(leg, i)
        elif isinstance(leg, LoiterLeg):
            pl.loiter(leg, i)
        else:
            pl.surface(leg, i)
        if pl.rows and pl.rows[-1].leg.status == "no_path":
            break  # the vehicle is not where the next leg would start from
    return pl.result(time.perf_counter() - t0)


def plan_mission(mission: MissionSpec, seed: int = 0, max_memory_bytes: int | str | None = "auto") -> MissionResult:
    """Plan a whole mission: every leg in order from the start pose, transits with the mission's planner.

    Parameters
    ----------
    mission : MissionSpec
        A validated mission (:func:`ftastar.mission.load_mission`).
    seed : int
        Seed of the planning problems.
    max_memory_bytes : int, "auto" or None
        As :func:`ftastar.pipeline.prepare`.

    Returns
    -------
    MissionResult
        One row per leg (and per transit planned before a survey or loiter); the whole
        path with its leg index, waypoint flags, speeds and times.  Planning stops at the
        first leg without a path (its row has status ``no_path``).

    Raises
    ------
    InputError
        A bad mission (a point on land or under the seabed, a survey polygon outside the
        world, a speed above cruise, lat/lon without a geographic frame).
    """
    return plan_prepared(prepare_mission(mission, seed, max_memory_bytes))


def goal_region_in(world: Any, spec: Any, field: str) -> Any:
    """The GoalRegion of a leg's ``region`` spec in ``world``; InputError naming ``field`` when it has no free voxel."""
    from ..errors import InputError
    from ..world.goal_region import goal_voxels, region_from_spec

    try:
        region = region_from_spec(spec, world)
        if len(goal_voxels(world, region).voxels()) == 0:
            raise InputError(field, f"{region.describe()} holds no free voxel of the map (inside obstacles, the seabed "
                                    "or outside the world)")
    except InputError as err:
        raise InputError(field if not err.field.startswith(field) else err.field, err.problem) from None
    return region
