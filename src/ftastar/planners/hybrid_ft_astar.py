"""Kinodynamic FT-A* (``hybrid-ft-astar``): Hybrid A* in the vehicle's state space with the FT safety cost.

The search (:mod:`ftastar.search.hybrid`) expands motion primitives of the
vehicle -- arcs left, straight and right at the turning radius, each climbing,
level or diving by one flight-path-angle level -- from continuous states binned
into cells (position cell x heading bin x pitch level), so every path it returns
is flyable by construction: 3D curvature <= 1 / rho, |pitch| <= the climb limit,
continuous heading and pitch.  The cost of a primitive is its length weighted by
the FT safety potential, ``(1 + lam E) ds`` (the risk form of D11, as
``ft-astar-risk``), so the paths keep FT-A*'s clearance.  The heuristic is the
maximum of the obstacle-aware grid distance (one backward Dijkstra,
:mod:`ftastar.search.holonomic`) and a 3D Dubins length bound; analytic expansion
tries a 3D Dubins (Vana-Owen) curve to the goal pose from level states.

When no flyable path exists on the lattice at cruise, the vehicle's slower
profiles (tighter turns, steeper climbs; D15) are tried in turn; only when every
profile's lattice is exhausted is the result ``no_path``.  See docs/kinodynamic.md.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import InputError
from ..fields.safety import cell_bounds
from ..path.dubins import wrap_angle
from ..path.dubins3d import dubins3d_shortest
from ..search.holonomic import HolonomicHeuristic, holonomic_heuristic
from ..search.hybrid import BYTES_PER_STATE, HybridOutcome, Lattice, hybrid_search
from ..world import validity as V
from .base import PlanningProblem, PlanResult
from .common import flight_profiles, zero_length_result
from .ft_astar import FIELD, KINO_LAM, field_params_from, field_stats, problem_field
from .params import MAX_EXPANSIONS, Configurable, Param, ParamSet
from .registry import register

#: Largest spacing of the returned samples, metres (the PlanResult convention).
OUTPUT_STEP_M = 0.5
#: Cell edge (metres, at least) on which the field's bounds for the obstacle-aware heuristic are evaluated.
BOUND_CELL_M = 4.0


@register("hybrid-ft-astar")
class HybridFTAStarPlanner(Configurable):
    """Kinodynamic FT-A*: Hybrid A* over (x, y, z, heading, pitch) with the FT safety cost.

    Every returned path is a chain of the vehicle's motion primitives plus a final 3D
    Dubins curve: curvature <= 1 / turning radius, |pitch| <= climb limit, C1.  Start and
    goal headings come from the scenario (``start_heading_deg``, ``goal_heading_deg``;
    free when absent).  Parameters: :attr:`params` (``--help-params``).
    """

    name = "hybrid-ft-astar"
    params = ParamSet(
        Param("heading_bins", "int", 72, "heading cells per turn", lo=4, hi=3600),
        Param("pitch_levels", "int", 2, "flight-path-angle levels each side of level flight (0 = level only)",
              lo=0, hi=20),
        Param("primitive_length_m", "float", None, "3D arc length of a motion primitive, metres "
              "(null = 2 voxels, at least what one pitch level needs)", lo=0.0, lo_open=True, optional=True),
        Param("cell_m", "float", None, "edge of a position cell, metres (null = the voxel size)", lo=0.0,
              lo_open=True, optional=True),
        Param("steer_levels", "int", 3, "turn rates per primitive family: 3 (left, straight, right) or 5 "
              "(with half turns)", choices=(3, 5)),
        Param("heuristic_weight", "float", 1.2, "weighted-A* factor on the heuristic (1 = no inflation; the cost "
              "found is within this factor of the lattice's best, up to the holonomic heuristic's own factor)",
              lo=1.0),
        Param("holonomic", "str", "grid", "obstacle-aware heuristic: grid (the coarse grid's cost-to-go, as Hybrid "
              "A*: bounded-suboptimal), admissible (scaled to a lower bound), off (Dubins bound only)",
              choices=("grid", "admissible", "off")),
        Param("shot_every", "int", 50, "expansions between analytic-expansion tries far from the goal", lo=1),
        Param("shot_near", "int", 5, "expansions between analytic-expansion tries within shot_radius_m", lo=1),
        Param("refine_expansions", "int", 20_000, "after the first path, expansions spent looking for a cheaper one "
              "(null = until the queue proves the best)", lo=0, optional=True),
        Param("shot_radius_m", "float", None, "always try the analytic expansion within this distance of the goal, "
              "metres (null = 4 turning radii)", lo=0.0, optional=True),
        Param("turning_radius_m", "float", None, "override the vehicle's turning radius, metres (null = vehicle's; "
              "then only that profile is tried)", lo=0.0, lo_open=True, optional=True),
        Param("pitch_limit_deg", "float", None, "override the vehicle's climb limit, degrees (null = vehicle's)",
              lo=0.0, hi=90.0, lo_open=True, hi_open=True, optional=True),
        Param("slow_profiles", "bool", True, "try the vehicle's slower, tighter profiles when cruise has no path"),
        Param("slow_profile_weight", "float", 1.5, "heuristic weight on the slower profiles (tried only when cruise "
              "found nothing within its budget, so a greedier search that finds a flyable path at all)", lo=1.0),
        Param("profile_expansions", "int", 200_000, "expansions a profile may use before the next, slower one is "
              "tried (the last profile has the rest of the budget)", lo=1),
        Param("max_time_s", "float", 60.0, "wall-clock budget of the whole plan, seconds (status 'limit')", lo=0.0,
              lo_open=True),
        KINO_LAM, FIELD, MAX_EXPANSIONS,
    )

    def check(self) -> None:
        self.field_params = field_params_from(self.field)

    # ---------------------------------------------------------------- the plan
    def plan(self, problem: PlanningProblem) -> PlanResult:
        same = zero_length_result(problem, self.name)
        if same is not None:
            return same
        t0 = time.perf_counter()
        deadline = t0 + self.max_time_s
        world = problem.world
        field = problem_field(problem, self.field_params) if self.lam > 0 else None
        holo = self._holonomic(problem) if self.holonomic != "off" else None
        profiles = flight_profiles(problem, self.turning_radius_m, self.pitch_limit_deg)
        if not self.slow_profiles:
            profiles = profiles[:1]
        stats: dict[str, Any] = {"lam": self.lam, "heuristic_weight": self.heuristic_weight,
                                 "goal_heading_given": problem.goal_heading_rad is not None,
                                 "start_heading_given": problem.start_heading_rad is not None}
        if field is not None:
            stats |= field_stats(field)
        if holo is not None:
            stats |= {"holonomic_cell_m": float(holo.cell[0]), "holonomic_build_s": holo.build_s,
                      "holonomic_cached": self._holo_cached}
        if holo is not None and not math.isfinite(holo.at(problem.start_m)):
            return PlanResult(self.name, "no_path", total_time_s=time.perf_counter() - t0, stats=stats,
                              message="no path: the goal cannot be reached from the start even without turning "
                                      "limits (the obstacle-aware distance is infinite)")
        tries = []
        expanded = 0
        search_s = 0.0
        out: HybridOutcome | None = None
        for n_try, (speed, rho, pitch) in enumerate(profiles):
            lattice = self._lattice(world, rho, pitch)
            budget = None if world.caches.max_state_bytes is None else int(world.caches.max_state_bytes)
            last = n_try == len(profiles) - 1
            left = None if self.max_expansions is None else self.max_expansions - expanded
            cap = left if last else min(left or self.profile_expansions, self.profile_expansions)
            out = hybrid_search(
                world.occupancy, lattice, problem.start_m, self._start_headings(problem, lattice),
                problem.goal_m, problem.goal_heading_rad, self._shot_fn(problem, field, rho, pitch),
                field_source=field, lam=self.lam, holonomic=holo,
                heuristic_weight=self.heuristic_weight if n_try == 0 else max(self.heuristic_weight,
                                                                              self.slow_profile_weight),
                shot_every=self.shot_every, shot_near=self.shot_near, refine_expansions=self.refine_expansions,
                shot_radius_m=4.0 * rho if self.shot_radius_m is None else self.shot_radius_m,
                max_expansions=cap, deadline=deadline, max_state_bytes=budget)
            expanded += out.expanded
            search_s += out.search_time_s
            tries.append({"speed_m_s": speed, "turning_radius_m": rho, "pitch_limit_deg": math.degrees(pitch),
                          "heuristic_weight": self.heuristic_weight if n_try == 0 else max(
                              self.heuristic_weight, self.slow_profile_weight),
                          "status": out.status, "reason": out.reason, "expanded": out.expanded,
                          "states": out.states, "shots": out.shots, "state_bytes": out.state_bytes,
                          "field_fill_s": out.field_fill_s, "shot_s": out.shot_time_s,
                          "primitive_length_m": lattice.primitive_length_m})
            profile_cap = not last and out.status == "limit" and out.reason == "expansions" and (
                left is None or left > self.profile_expansions)
            if out.status == "found" or not (out.status == "no_path" or profile_cap):
                break
        assert out is not None
        stats["profiles_tried"] = tries
        stats.update(turning_radius_m=rho, pitch_limit_deg=math.degrees(pitch), planned_speed_m_s=speed,
                     slowed_down=speed < problem.limits.cruise_speed_m_s - 1e-9, states=out.states,
                     states_replaced=out.replaced, analytic_shots=out.shots, state_bytes=out.state_bytes,
                     state_bytes_per_state=BYTES_PER_STATE)
        total = time.perf_counter() - t0
        if out.status != "found":
            if out.status == "limit":
                msg = (f"stopped by the {out.reason} budget after {expanded:,} expanded states over "
                       f"{len(tries)} speed profile(s); no flyable path found yet (not a proof that none exists)")
            else:
                rhos = ", ".join(f"{t['turning_radius_m']:.1f} m / {t['pitch_limit_deg']:.1f} deg" for t in tries)
                msg = (f"no flyable path on the lattice: every state reachable within the turning radius and "
                       f"climb limit was expanded ({expanded:,} states; turning radius / climb limit tried: {rhos})")
            stats["limit_reason"] = out.reason
            return PlanResult(self.name, out.status, expanded_nodes=expanded, search_time_s=search_s,
                              total_time_s=total, stats=stats, message=msg)
        S = out.samples  # primitives and shot are sampled <= OUTPUT_STEP_M apart
        S[0, :3] = problem.start_m
        S[-1, :3] = problem.goal_m
        # a smooth curve (metrics measure its curvature instead of calling the polyline's corners unbounded)
        stats.update(cost=out.cost, lattice_nodes=int(len(out.nodes)), smoothed=True)
        wp = np.vstack([out.nodes, problem.goal_m[None, :]])
        return PlanResult(self.name, "found", wp, samples=S[:, :3], expanded_nodes=expanded, search_time_s=search_s,
                          total_time_s=total, stats=stats, headings_rad=wrap_angle(S[:, 3]), pitch_rad=S[:, 4])

    # ---------------------------------------------------------------- pieces
    def _lattice(self, world, rho: float, pitch: float) -> Lattice:
        res = np.asarray(world.grid.resolution, dtype=np.float64)
        levels = self.pitch_levels
        dgamma = pitch / levels if levels else 0.0
        need = 1.5 * dgamma * rho  # one pitch level within a primitive needs q = dgamma / L < 1 / rho
        length = self.primitive_length_m if self.primitive_length_m is not None else max(2.0 * res.max(), need)
        if dgamma * rho >= length:
            raise InputError("planner.primitive_length_m",
                             f"{length:g} m is too short to change the pitch by one level ({math.degrees(dgamma):.2f}"
                             f" deg) at turning radius {rho:.2f} m; use >= {need:.2f} m or more pitch_levels")
        c = res if self.cell_m is None else np.full(3, float(self.cell_m))
        cell = (float(c[0]), float(c[1]), float(c[2]))
        step = min(OUTPUT_STEP_M, 0.5 * float(res.min()))
        return Lattice(rho, pitch, self.heading_bins, levels, float(length), step, cell, self.steer_levels)

    def _start_headings(self, problem: PlanningProblem, lattice: Lattice) -> np.ndarray:
        if problem.start_heading_rad is not None:
            return np.array([float(problem.start_heading_rad)])
        return np.arange(lattice.heading_bins) * (2.0 * math.pi / lattice.heading_bins)

    def _holonomic(self, problem: PlanningProblem) -> HolonomicHeuristic:
        """The obstacle-aware cost-to-go of this goal (cached by the world while goal, field and mode match)."""
        world = problem.world
        key = (id(world.occupancy), tuple(problem.goal_m), tuple(problem.start_m), self.lam, self.field_params,
               problem.motion, self.holonomic)
        cached = world.caches.goal_heuristic
        if cached is not None and cached[0] == key:
            self._holo_cached = True
            return cached[1]
        self._holo_cached = False
        weights = None
        if self.lam > 0:
            params, motion, lam = self.field_params, problem.motion, self.lam

            def weights(origin, cell, shape):
                # bounds on cells k times coarser hold for every fine cell inside (k^3 fewer evaluations)
                k = max(1, int(BOUND_CELL_M // float(np.min(cell))))
                coarse = tuple(-(-n // k) for n in shape)
                lo, hi = cell_bounds(world, params, motion, origin, np.asarray(cell) * k, coarse)
                up = tuple(slice(0, n) for n in shape)
                lo = lo.repeat(k, 0).repeat(k, 1).repeat(k, 2)[up]
                hi = hi.repeat(k, 0).repeat(k, 1).repeat(k, 2)[up]
                return 1.0 + lam * lo, 1.0 + lam * hi

        h = holonomic_heuristic(world, problem.goal_m, problem.start_m, cell_weights=weights,
                                admissible=self.holonomic == "admissible")
        world.caches.goal_heuristic = (key, h)
        return h

    def _shot_fn(self, problem: PlanningProblem, field, rho: float, pitch: float):
        world = problem.world
        occ = world.occupancy
        goal = problem.goal_m
        step = min(OUTPUT_STEP_M, 0.5 * float(np.min(world.grid.resolution)))
        lam = self.lam

        def shot(pose: np.ndarray):
            x, y, z, h, _ = pose
            if problem.goal_heading_rad is not None:
                ends = [float(problem.goal_heading_rad)]
            else:
                ends = [math.atan2(goal[1] - y, goal[0] - x)]
            best = None
            for gh in ends:
                try:
                    path = dubins3d_shortest((x, y, z, h), (*goal, gh), rho, pitch)
                except ValueError:
                    continue
                S = path.sample(step)
                P = np.ascontiguousarray(S[:, :3])
                if not V.segments_free(occ, P[:-1], P[1:]).all():
                    continue
                ds = np.linalg.norm(np.diff(P, axis=0), axis=1)
                e = field.at(world, 0.5 * (P[:-1] + P[1:])).astype(np.float64) if field is not None else 0.0
                cost = float(np.sum(ds * (1.0 + lam * e)))
                if best is None or cost < best[1]:
                    best = (S, cost)
            return best

        return shot

