"""Any OMPL geometric planner on our world, with our collision model (optional extra).

``OMPLPlanner("RRTstar", max_time_s=5)`` (or ``make_planner("ompl:RRTstar")``)
plans in ``RealVectorStateSpace(3)`` bounded by the world box, with

* a state validity checker that looks the state's voxel up in the *inflated*
  occupancy (the compiled ``world.validity.point_free`` rule: outside the grid = invalid), and
* a :class:`ompl.base.MotionValidator` subclass whose ``checkMotion`` runs our
  exact supercover traversal (``world.validity.segment_free``),

so OMPL planners and our RRT/RRT* see exactly the same obstacles.  The
objective is path length (``PathLengthOptimizationObjective``).

Notes on the OMPL 2.0 (nanobind) Python bindings, as explored for this module:

* ``SpaceInformation.setStateValidityChecker`` accepts a plain Python callable
  ``f(state) -> bool``; states index like sequences (``state[0]``).
* A Python subclass of ``ob.MotionValidator`` overriding the two-argument
  ``checkMotion(s1, s2)`` works (nanobind trampoline) and is installed with
  ``si.setMotionValidator(mv)``.  Only the two-argument overload is
  implemented in Python (the three-argument one reporting the last valid state
  is not); every planner exposed by the 2.0.1 bindings, the KPIECE family
  included, returned collision-free paths in our checks.
* ``Planner.params()`` cannot be converted to Python; planner parameters are
  set through the ``set<Name>`` methods instead (``goal_bias=0.1`` ->
  ``setGoalBias(0.1)``).
* ``ompl.util.RNG.setSeed`` seeds OMPL's global generator; OMPL only honours it
  before the first random number is drawn in the process, so an explicit
  ``seed`` is reproducible only in a fresh process and only with a termination
  that does not depend on time -- OMPL planners here always run on a time budget,
  so results vary from run to run.
* At interpreter exit nanobind may print "leaked instances" warnings for the
  Python-subclassed validator; they are harmless.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from ..errors import InputError
from ..numba_cache import key_cache_on_sources
from ..world.validity import Occupancy
from ..world.validity import segment_free as _segment_free
from .base import PlanningProblem, PlanResult
from .common import SEED, BudgetedPlanner
from .ompl_common import (
    HAVE_OMPL,
    available_planners,
    box_bounds,
    check_range,
    ob,
    og,
    ou,
    planner_settings,
    seed_once,
    solve_timed,
    split_settings,
    state_checker,
)
from .params import Param, ParamSet

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("aco.py", "ompl_bridge.py", "ompl_common.py", "rrt.py", "../world/validity.py"))

__all__ = ["HAVE_OMPL", "OMPLPlanner", "available_planners"]


@njit(cache=True)
def _motion_free(slot, data, shape, origin, res, block, nblocks, ax, ay, az, bx, by, bz):
    occ = Occupancy(slot, data, shape, origin, res, block, nblocks)
    p = np.empty(3)
    q = np.empty(3)
    p[0] = ax
    p[1] = ay
    p[2] = az
    q[0] = bx
    q[1] = by
    q[2] = bz
    return _segment_free(occ, p, q)


if HAVE_OMPL:

    class _GridMotionValidator(ob.MotionValidator):
        """checkMotion through our exact voxel traversal."""

        def __init__(self, si, check):
            super().__init__(si)
            self._check = check
            self.calls = 0

        def checkMotion(self, s1, s2):
            self.calls += 1
            return self._check(s1[0], s1[1], s1[2], s2[0], s2[1], s2[2])


class OMPLPlanner(BudgetedPlanner):
    """An OMPL geometric planner by name, on our grid collision model.

    Parameters
    ----------
    planner_name : str
        e.g. ``RRTstar``, ``InformedRRTstar``, ``BITstar``, ``RRTConnect``, ``PRMstar``.
    **values
        The declared :attr:`params` (``max_time_s``, ``range_m``, ``seed``, ``simplify``)
        and the planner's own settings as ``snake_case`` names of its ``set<Name>``
        methods, e.g. ``goal_bias=0.05``, ``rewire_factor=1.1``, ``informed_sampling=True``.
    """

    params = ParamSet(
        Param("max_time_s", "float", 5.0, "wall-clock budget handed to Planner.solve, seconds", lo=0.0, lo_open=True),
        Param("range_m", "float", None, "steering range (setRange), metres; null = OMPL's default (0.2 x diagonal)",
              lo=0.0, lo_open=True, optional=True),
        SEED,
        Param("simplify", "bool", False, "run OMPL's PathSimplifier.simplifyMax on the solution"),
    )

    def __init__(self, planner_name: str, **values):
        if not HAVE_OMPL:
            raise InputError("planner", "the OMPL bridge needs the optional 'ompl' package (pip install ftastar[ompl]); "
                             "it is not importable")
        valid = available_planners()
        if planner_name not in valid:
            raise InputError("planner", f"{planner_name!r} is not an OMPL geometric planner; valid: {', '.join(valid)}")
        self.planner_name = planner_name
        self.name = f"ompl:{planner_name}"
        self._cls = getattr(og, planner_name)
        own, self._setters = split_settings(planner_name, values, self.params)
        super().__init__(**own)

    def check(self) -> None:
        check_range(self._cls, self.planner_name, self.range_m)

    @staticmethod
    def planner_settings(planner_name: str) -> list[str]:
        """The snake_case names of an OMPL planner's own settings (its ``set<Name>`` methods)."""
        return planner_settings(getattr(og, planner_name))

    def solve(self, problem: PlanningProblem, t0: float) -> PlanResult:
        w = problem.world
        g = w.grid
        occ = w.occupancy
        seed = problem.seed if self.seed is None else self.seed
        ou.setLogLevel(ou.LOG_WARN)
        seed_applied = seed_once(seed)

        space = ob.RealVectorStateSpace(3)
        space.setBounds(box_bounds(g))  # the upper faces belong to no voxel; samples stay strictly inside
        si = ob.SpaceInformation(space)
        state_ok = state_checker(w)

        def motion_ok(ax, ay, az, bx, by, bz):
            return _motion_free(*occ, ax, ay, az, bx, by, bz)

        # compile (or load) the checkers before OMPL's clock starts
        motion_ok(*problem.start_m, *problem.start_m)
        state_ok(problem.start_m)
        si.setStateValidityChecker(state_ok)
        mv = _GridMotionValidator(si, motion_ok)
        si.setMotionValidator(mv)
        si.setup()
        start = space.allocState()
        goal = space.allocState()
        for a in range(3):
            start[a] = float(problem.start_m[a])
            goal[a] = float(problem.goal_m[a])
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal)
        obj = ob.PathLengthOptimizationObjective(si)
        pdef.setOptimizationObjective(obj)
        planner = self._cls(si)
        st, search_time, n_vertices = solve_timed(planner, self.planner_name, self._setters, pdef, si,
                                                  self.max_time_s, self.range_m)
        stats = {"ompl_status": st, "motion_checks": int(mv.calls), "seed": seed, "seed_applied": seed_applied,
                 "range_m": float(planner.getRange()) if hasattr(planner, "getRange") else None}
        if hasattr(planner, "numIterations"):
            stats["iterations"] = int(planner.numIterations())
        if not pdef.hasExactSolution():
            kind = "limit" if st in ("Timeout", "Approximate solution") else "failed"
            del planner, pdef, mv, si, space
            return PlanResult(self.name, kind, expanded_nodes=n_vertices, search_time_s=search_time,
                              total_time_s=time.perf_counter() - t0, stats=stats,
                              message=f"OMPL {self.planner_name}: no exact solution within {self.max_time_s:g} s ({st})")
        path = pdef.getSolutionPath()
        stats["ompl_length_m"] = float(path.length())
        if self.simplify:
            ps = og.PathSimplifier(si)
            ps.simplifyMax(path)
        wp = np.array([[path.getState(i)[a] for a in range(3)] for i in range(path.getStateCount())], dtype=np.float64)
        wp[0] = problem.start_m
        wp[-1] = problem.goal_m
        del planner, pdef, mv, si, space
        return PlanResult(self.name, "found", wp, expanded_nodes=n_vertices, search_time_s=search_time,
                          total_time_s=time.perf_counter() - t0, stats=stats)
