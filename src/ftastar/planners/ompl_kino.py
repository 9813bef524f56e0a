"""OMPL planners in the Dubins-airplane state space: the kinodynamic peers (``ompl-kino:<Planner>``).

``make_planner("ompl-kino:RRTstar", max_time_s=10)`` plans in
``ob.VanaOwenStateSpace(rho, max_pitch)`` (OMPL 2.0.1): a state is x, y, z (metres,
bounded by the world box), pitch (bounded by +-max_pitch by the space itself) and yaw
(SO(2)); ``state[0..2]`` are the position, ``state[3]`` the pitch, ``getYaw()`` /
``getPitch()`` the angles.  A motion between two states is the shortest Vana-Owen
curve (horizontal curvature and pitch bounded), so every edge honours the vehicle's
turning radius rho and climb limit by construction.

* **Validity**: the state's voxel in the *inflated* occupancy (the compiled
  ``world.validity.point_free``; outside the grid = invalid).
* **Motions**: :class:`~ftastar.planners.ompl_vana_owen.ExactVanaOwenValidator`, a Python
  ``ob.MotionValidator`` that refuses a curve whose pitch leaves the limit (OMPL's solver
  bounds only the first vertical arc; the last can loop through the vertical) and runs our
  exact supercover traversal between points <= 0.5 m apart on the *real* Vana-Owen curve
  (:func:`~ftastar.planners.ompl_vana_owen.motion_samples`).
  OMPL's own ``VanaOwenMotionValidator`` (the 2.0.1 bindings have no
  ``DiscreteMotionValidator``) checks OMPL's interpolated points, which stray from the curve
  (up to ~1.5 m, see :mod:`~ftastar.planners.ompl_vana_owen`): with it, an RRTstar run
  (``range_m=100``) on a generated world (20 obstacles, seed 3) found a "solution" whose real
  curve clipped an obstacle.
* **Objective**: ``MultiOptimizationObjective`` of ``PathLengthOptimizationObjective``
  (weight 1) and a clearance objective of weight 1 whose motion cost is
  ``lam * mean(E) * length``, E the unit safety field of FT-A* sampled every 0.5 m on
  the chord between the motion's end states -- the cost of ``ft-astar-risk`` and of
  the hybrid planner, integral of ``(1 + lam E) ds``.  A Python subclass of
  ``ob.StateCostIntegralObjective`` does *not* work in the 2.0.1 bindings: its
  ``stateCost`` override is never called from C++ (the motion cost stays the plain
  length), so the clearance objective subclasses ``ob.OptimizationObjective`` and
  overrides ``motionCost``, which is dispatched.  Its cost-to-go heuristic is zero,
  so the sum stays admissible (the length heuristic is OMPL's).
* **Headings**: OMPL needs a yaw at both ends.  ``problem.start_heading_rad`` /
  ``goal_heading_rad`` when given; when free, ``free_headings`` (default 8) yaws evenly
  spaced from the horizontal start -> goal direction, as several start states (a tree
  rooted at each) and an ``ob.GoalStates`` goal.  One yaw (the direct direction, as first
  planned) strands the planners in clutter: on generated worlds of 80 obstacles the start
  often faces an obstacle closer than a turn can avoid, and RRT/RRT*/KPIECE1 never left the
  start in 10 s.  ``stats``: ``start_heading_rad`` / ``goal_heading_rad`` (of the returned
  path; None before one is found with a free end), ``start_heading_given``,
  ``goal_heading_given``.  Pitch is 0 at both ends.
* **The returned path** is the real curve through OMPL's solution states, sampled <= 0.5 m
  apart by the same :func:`~ftastar.planners.ompl_vana_owen.curve_samples` the motion
  validator checked, and re-checked once more with ``validity.segments_free`` between
  consecutive samples (a path that fails is status ``failed``, never returned).
  ``stats["flyable"]`` is the independent :func:`ftastar.path.verify.check_flyable` verdict,
  ``stats["ompl_interpolation_stray_m"]`` how far OMPL's own interpolation strays from it.
* No exact solution within the budget is status ``limit`` (a budget stop, not "no path").

``SST`` is not among the geometric planners of the 2.0.1 bindings (only
``ompl.control`` has it, which needs a control space); the tested peers are
``RRTstar``, ``BITstar``, ``RRT`` and ``KPIECE1`` (any ``ompl.geometric`` planner name is
accepted).  docs/baselines.md has the measurements.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import InputError
from ..formatting import fmt_point
from ..path.verify import check_flyable
from ..world.validity import segments_free
from .base import PlanningProblem, PlanResult
from .common import SEED, BudgetedPlanner
from .ft_astar import FIELD, KINO_LAM, field_params_from, problem_field
from .ompl_common import (
    HAVE_OMPL,
    FieldLookup,
    available_planners,
    box_bounds,
    check_range,
    finite_or_none,
    ob,
    og,
    ou,
    planner_settings,
    seed_once,
    solve_timed,
    split_settings,
    state_checker,
)
from .ompl_vana_owen import ExactVanaOwenValidator, curve_samples
from .params import Param, ParamSet

#: the peers the tests and the benchmark run
TESTED = ("RRTstar", "BITstar", "RRT", "KPIECE1")
#: spacing of the motion validator's state checks and of the returned samples, metres
CHECK_STEP_M = 0.5

if HAVE_OMPL:

    class ClearanceObjective(ob.OptimizationObjective):
        """Motion cost ``lam * mean(E on the chord) * motion length`` (E: the unit safety field)."""

        def __init__(self, si: Any, space: Any, lookup: FieldLookup, lam: float):
            super().__init__(si)
            self._space = space
            self._lookup = lookup
            self._lam = float(lam)
            self.calls = 0

        def stateCost(self, s: Any) -> Any:
            return ob.Cost(self._lam * self._lookup(s[0], s[1], s[2]))

        def motionCost(self, s1: Any, s2: Any) -> Any:
            self.calls += 1
            if self._lam == 0.0:
                return ob.Cost(0.0)
            e = self._lookup.segment_mean((s1[0], s1[1], s1[2]), (s2[0], s2[1], s2[2]), CHECK_STEP_M)
            if e == 0.0:
                return ob.Cost(0.0)
            return ob.Cost(self._lam * e * self._space.distance(s1, s2))


class OMPLKinoPlanner(BudgetedPlanner):
    """An OMPL geometric planner in the Vana-Owen (Dubins-airplane) state space, on our collision model.

    Parameters
    ----------
    planner_name : str
        An ``ompl.geometric`` planner, e.g. ``RRTstar``, ``BITstar``, ``KPIECE1``.
    **values
        The declared :attr:`params` and the planner's own settings as ``snake_case``
        names of its ``set<Name>`` methods (``rewire_factor=0.5``, ``goal_bias=0.1``).
    """

    params = ParamSet(
        Param("max_time_s", "float", 30.0, "wall-clock budget handed to Planner.solve, seconds", lo=0.0,
              lo_open=True),
        Param("turning_radius_m", "float", None, "override the vehicle's turning radius, metres (null = vehicle's)",
              lo=0.0, lo_open=True, optional=True),
        Param("pitch_limit_deg", "float", None, "override the vehicle's climb limit, degrees (null = vehicle's)",
              lo=0.0, hi=90.0, lo_open=True, hi_open=True, optional=True),
        Param("range_m", "float", None, "steering range (setRange), metres; null = 4 x the turning radius",
              lo=0.0, lo_open=True, optional=True),
        Param("free_headings", "int", 8, "yaws offered at an end whose heading is free (evenly spaced from the "
              "direct start -> goal direction; 1 = that direction only)", lo=1, hi=360),
        KINO_LAM, FIELD, SEED,
    )

    def __init__(self, planner_name: str, **values: Any):
        if not HAVE_OMPL:
            raise InputError("planner", "the OMPL kinodynamic peers need the optional 'ompl' package "
                             "(pip install ftastar[ompl]); it is not importable")
        valid = available_planners()
        if planner_name not in valid:
            raise InputError("planner", f"{planner_name!r} is not an OMPL geometric planner; valid: "
                             f"{', '.join(valid)} (SST is not in the 2.0.1 geometric bindings)")
        self.planner_name = planner_name
        self.name = f"ompl-kino:{planner_name}"
        self._cls = getattr(og, planner_name)
        own, self._setters = split_settings(planner_name, values, self.params)
        super().__init__(**own)

    def check(self) -> None:
        self.field_params = field_params_from(self.field)
        check_range(self._cls, self.planner_name, self.range_m)

    @staticmethod
    def planner_settings(planner_name: str) -> list[str]:
        """The snake_case names of an OMPL planner's own settings (its ``set<Name>`` methods)."""
        return planner_settings(getattr(og, planner_name))

    def limits(self, problem: PlanningProblem) -> tuple[float, float]:
        """(turning radius m, climb limit rad): the overrides, else the vehicle's cruise profile."""
        rho = self.turning_radius_m if self.turning_radius_m is not None else problem.limits.turning_radius_m
        pitch = (math.radians(self.pitch_limit_deg) if self.pitch_limit_deg is not None
                 else problem.limits.max_pitch_rad)
        if not (rho > 0 and math.isfinite(rho)):
            raise InputError("vehicle.turning_radius_m", f"must be > 0 for the kinodynamic planners, got {rho!r}")
        if not (0 < pitch < math.pi / 2):
            raise InputError("vehicle.max_pitch", f"must be in (0, 90) deg, got {math.degrees(pitch):g} deg")
        return float(rho), float(pitch)

    def end_yaws(self, given: float | None, direct: float) -> list[float]:
        """The yaws offered to OMPL at one end: the given heading, else ``free_headings`` evenly
        spaced ones starting with the direct start -> goal direction."""
        if given is not None:
            return [float(given)]
        n = int(self.free_headings)
        return [math.remainder(direct + 2.0 * math.pi * k / n, 2.0 * math.pi) for k in range(n)]

    @staticmethod
    def headings(problem: PlanningProblem) -> tuple[float, float]:
        """(start yaw, goal yaw) rad: the problem's, else the horizontal start -> goal direction."""
        d = problem.goal_m - problem.start_m
        free = math.atan2(float(d[1]), float(d[0])) if math.hypot(d[0], d[1]) > 0 else 0.0
        s = free if problem.start_heading_rad is None else float(problem.start_heading_rad)
        g = free if problem.goal_heading_rad is None else float(problem.goal_heading_rad)
        return s, g

    def solve(self, problem: PlanningProblem, t0: float) -> PlanResult:
        w = problem.world
        rho, pmax = self.limits(problem)
        seed = problem.seed if self.seed is None else self.seed
        ou.setLogLevel(ou.LOG_NONE)  # the Vana-Owen solver logs an error for every pair it cannot connect
        seed_applied = seed_once(seed)
        lookup = FieldLookup(w, problem_field(problem, self.field_params))

        space = ob.VanaOwenStateSpace(rho, pmax)
        space.setBounds(box_bounds(w.grid))
        si = ob.SpaceInformation(space)
        ok = state_checker(w)
        checks = [0]

        def state_ok(s: Any) -> bool:
            checks[0] += 1
            return ok(s)

        state_ok(problem.start_m)  # compile (or load) the checkers before OMPL's clock starts
        lookup.segment_mean(problem.start_m, problem.goal_m)
        si.setStateValidityChecker(state_ok)
        mv = ExactVanaOwenValidator(si, space, w, CHECK_STEP_M, pmax)
        si.setMotionValidator(mv)
        si.setStateValidityCheckingResolution(CHECK_STEP_M / space.getMaximumExtent())
        si.setup()

        yaw0, yaw1 = self.headings(problem)
        start_yaws = self.end_yaws(problem.start_heading_rad, yaw0)
        goal_yaws = self.end_yaws(problem.goal_heading_rad, yaw1)
        keep = []  # OMPL keeps raw pointers to these states: they must outlive the solve

        def pose(p: np.ndarray, yaw: float) -> Any:
            st = space.allocState()
            for a in range(3):
                st[a] = float(p[a])
            st.setYaw(float(yaw))
            st.setPitch(0.0)
            keep.append(st)
            return st

        pdef = ob.ProblemDefinition(si)
        for yaw in start_yaws:
            pdef.addStartState(pose(problem.start_m, yaw))
        if len(goal_yaws) == 1:
            pdef.setGoalState(pose(problem.goal_m, goal_yaws[0]))
        else:
            goals = ob.GoalStates(si)
            for yaw in goal_yaws:
                goals.addState(pose(problem.goal_m, yaw))
            keep.append(goals)
            pdef.setGoal(goals)
        obj = ob.MultiOptimizationObjective(si)
        obj.addObjective(ob.PathLengthOptimizationObjective(si), 1.0)
        clear = ClearanceObjective(si, space, lookup, self.lam)
        obj.addObjective(clear, 1.0)
        pdef.setOptimizationObjective(obj)

        planner = self._cls(si)
        range_m = self.range_m if self.range_m is not None else 4.0 * rho
        st_text, search_time, n_vertices = solve_timed(
            planner, self.planner_name, self._setters, pdef, si, self.max_time_s,
            range_m if hasattr(planner, "setRange") else None)
        stats: dict[str, Any] = {
            "ompl_status": st_text, "vertices": n_vertices, "state_checks": int(checks[0]),
            "motion_checks": int(mv.calls), "motion_check_fallbacks": int(mv.fallbacks),
            "pitch_refusals": int(mv.pitch_refusals),
            "clearance_cost_calls": int(clear.calls), "seed": seed, "seed_applied": seed_applied,
            "range_m": float(range_m) if hasattr(planner, "setRange") else None,
            "turning_radius_m": rho, "pitch_limit_deg": math.degrees(pmax), "lam": self.lam,
            "start_heading_rad": yaw0 if len(start_yaws) == 1 else None,
            "goal_heading_rad": yaw1 if len(goal_yaws) == 1 else None,
            "start_heading_given": problem.start_heading_rad is not None,
            "goal_heading_given": problem.goal_heading_rad is not None,
            "free_headings": int(self.free_headings),
            "field_fills": lookup.fills,
        }
        if hasattr(planner, "numIterations"):
            stats["iterations"] = int(planner.numIterations())

        def done(kind: str, message: str = "", **kw: Any) -> PlanResult:
            return PlanResult(self.name, kind, expanded_nodes=n_vertices, search_time_s=search_time,
                              total_time_s=time.perf_counter() - t0, stats=stats, message=message, **kw)

        if not pdef.hasExactSolution():
            kind = "limit" if st_text in ("Timeout", "Approximate solution") else "failed"
            return done(kind, f"OMPL {self.planner_name} (Vana-Owen space): no exact solution within "
                              f"{self.max_time_s:g} s ({st_text}); a budget stop, not a proof that no path exists")
        path = pdef.getSolutionPath()
        stats["ompl_length_m"] = float(path.length())
        stats["ompl_cost"] = finite_or_none(float(path.cost(obj).value()))
        stats["ompl_states"] = int(path.getStateCount())
        raw = _states(path)
        S, info = curve_samples(space, [path.getState(i) for i in range(path.getStateCount())], CHECK_STEP_M)
        stats["ompl_interpolation_stray_m"] = info["stray_m"]
        stats["fallback_motions"] = info["fallback_motions"]
        stats["start_heading_rad"], stats["goal_heading_rad"] = float(S[0, 3]), float(S[-1, 3])
        P = np.ascontiguousarray(S[:, :3])
        if np.abs(S[:, 4]).max() > pmax * (1.0 + 1e-9) + 1e-12:
            return done("failed", f"OMPL {self.planner_name}: the solution curve's pitch reaches "
                                  f"{math.degrees(np.abs(S[:, 4]).max()):.1f} deg > {math.degrees(pmax):.1f} deg; "
                                  "not returned")
        free = segments_free(w.occupancy, P[:-1], P[1:]) if len(P) > 1 else np.ones(0, dtype=bool)
        if not free.all():
            i = int(np.argmin(free))
            stats["colliding_segments"] = int(np.count_nonzero(~free))
            return done("failed", f"OMPL {self.planner_name}: the solution curve leaves free space between "
                                  f"{fmt_point(np.round(P[i], 3))} and {fmt_point(np.round(P[i + 1], 3))} m; "
                                  "not returned")
        fly = check_flyable(w, P, rho, pmax)
        stats.update(flyable=fly.ok, flyability=fly.message, max_curvature_1_m=fly.max_curvature_1_m,
                     max_pitch_deg_measured=math.degrees(fly.max_pitch_rad), smoothed=True)
        return done("found", waypoints=raw[:, :3].copy(), samples=P, headings_rad=S[:, 3].copy(), pitch_rad=S[:, 4].copy())


def _states(path: Any) -> np.ndarray:
    """(N, 5) x, y, z, yaw, pitch of a PathGeometric's states."""
    out = np.empty((path.getStateCount(), 5))
    for i in range(len(out)):
        s = path.getState(i)
        out[i] = (s[0], s[1], s[2], s.getYaw(), s.getPitch())
    return out


__all__ = ["CHECK_STEP_M", "TESTED", "OMPLKinoPlanner"]
