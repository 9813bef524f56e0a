"""The planner interface: every planner takes a :class:`PlanningProblem` and returns a :class:`PlanResult`.

As in OMPL, a planner sees the world only through its validity checking
(``world.occupancy`` with :mod:`ftastar.world.validity`: free points, free segments;
:func:`ftastar.search.space_for`: legal grid moves) and the problem's
start, goal and vehicle limits; planners are interchangeable by name through
:func:`ftastar.planners.registry.make_planner`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..fields.current_force import CurrentDrag
from ..fields.safety import Motion
from ..path.polyline import headings_and_pitch, polyline_length, resample_polyline

SAMPLE_STEP_M = 0.5


@dataclass
class Limits:
    """Vehicle limits a planner may use (SI units)."""

    radius_m: float = 0.0
    turning_radius_m: float = 10.0
    max_pitch_rad: float = np.deg2rad(30.0)
    cruise_speed_m_s: float = 1.5
    max_accel_m_s2: float = 0.2
    max_thrust_n: float = 50.0
    cruise_thrust_n: float = 10.0  # propulsion force at the planned steady motion (eq. 19's |tau|)
    #: slower alternatives (speed m/s, turning radius m, max pitch rad), tighter turns and steeper climbs
    slow_profiles: tuple = ()
    #: environmental force tau_E on the vehicle in the world frame (N), eq. 19; zero without a current
    env_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: power model of the energy objective: hotel load (W) + surge drag x speed / efficiency
    hotel_power_w: float = 0.0
    drag_lin_n_s_m: float = 0.0  # surge drag = drag_lin * V + drag_quad * V^2 (N)
    drag_quad_n_s2_m2: float = 0.0
    propulsive_efficiency: float = 1.0
    max_speed_m_s: float = float("inf")

    def power_w(self, speed_m_s):
        """Electrical power (W) holding a steady through-water speed (m/s): hotel + drag x speed / efficiency."""
        v = np.asarray(speed_m_s, dtype=float)
        return self.hotel_power_w + (self.drag_lin_n_s_m * v + self.drag_quad_n_s2_m2 * v * v) * v / \
            self.propulsive_efficiency


@dataclass
class PlanningProblem:
    """A query: world, start and goal (metres), vehicle limits, seed, optional start/goal headings, current.

    ``start_heading_rad`` / ``goal_heading_rad`` (from +x, counter-clockwise; None = free) are
    honoured by the kinodynamic planners; the grid planners and their smoothing ignore them.
    """

    world: Any
    start_m: np.ndarray
    goal_m: np.ndarray
    limits: Limits = field(default_factory=Limits)
    name: str = ""
    seed: int = 0
    start_heading_rad: float | None = None
    goal_heading_rad: float | None = None
    #: the water current (:class:`ftastar.currents.CurrentField`, t = 0 at departure); None = still water
    current: Any = None
    #: a goal region (:class:`ftastar.world.goal_region.GoalRegion`) instead of a goal point; None = point goal.
    #: ``goal_m`` then holds its representative point (the free region voxel centre nearest the start), which
    #: planners without goal sets plan to (docs/goal-regions.md)
    goal_region: Any = None

    def __post_init__(self):
        self.start_m = np.asarray(self.start_m, dtype=np.float64)
        self.goal_m = np.asarray(self.goal_m, dtype=np.float64)

    def goal_voxels(self):
        """The goal region's free voxels (:class:`~ftastar.world.goal_region.GoalVoxels`), None for a point goal.

        Computed on first use and kept (keyed on the region and the world's occupancy).
        """
        if self.goal_region is None:
            return None
        key = (id(self.goal_region), id(self.world.occupancy))
        cached = getattr(self, "_goal_voxels", None)
        if cached is None or cached[0] != key:
            from ..world.goal_region import goal_voxels

            cached = (key, goal_voxels(self.world, self.goal_region))
            self._goal_voxels = cached
        return cached[1]

    @property
    def motion(self) -> Motion:
        """The planned motion of eq. 19: cruise speed, the acceleration capability, and the
        surge thrust that holds cruise along the start-to-goal direction, and the current's drag as
        a local tau_E (docs/decisions.md D7, D17, D21)."""
        lim = self.limits
        d = self.goal_m - self.start_m
        n = float(np.linalg.norm(d))
        u = d / n if n > 0 else np.array([1.0, 0.0, 0.0])
        return Motion(lim.cruise_speed_m_s, lim.max_accel_m_s2, tuple(lim.cruise_thrust_n * u), lim.env_force_n,
                      self._current_drag())

    def _current_drag(self):
        """The current's tau_E (eq. 19) as a local force, one object per current (the field cache compares it)."""
        if self.current is None:
            return None
        cached = getattr(self, "_drag", None)
        if cached is None or cached.current is not self.current:
            g = self.world.grid
            cached = CurrentDrag(self.current, self.limits.drag_lin_n_s_m, self.limits.drag_quad_n_s2_m2,
                                 (np.asarray(g.origin, float), np.asarray(g.upper_m, float)))
            self._drag = cached
        return cached


@dataclass
class PlanResult:
    """What every planner returns.

    Attributes
    ----------
    planner : str
    status : {"found", "no_path", "limit", "failed"}
    waypoints : (N, 3) float, metres
        The planner's nodes (grid voxel centres, tree vertices, pruned points).
    samples : (M, 3) float, metres
        The final path sampled every <= 0.5 m (dense curve for smoothed paths).
    expanded_nodes : int
        Planner's node count: expanded voxels (grid search), tree size (RRT),
        distinct visited voxels (ACO).
    search_time_s, total_time_s : float
        Search alone; everything the planner did (fields, pruning, smoothing).
    stats : dict
        Planner-specific numbers (JSON-serialisable).
    """

    planner: str
    status: str
    waypoints: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    samples: np.ndarray | None = None
    expanded_nodes: int = 0
    search_time_s: float = 0.0
    total_time_s: float = 0.0
    stats: dict = field(default_factory=dict)
    message: str = ""
    headings_rad: np.ndarray | None = None
    pitch_rad: np.ndarray | None = None

    def __post_init__(self):
        self.waypoints = np.asarray(self.waypoints, dtype=np.float64).reshape(-1, 3)
        if self.samples is None and len(self.waypoints):
            self.samples = resample_polyline(self.waypoints, SAMPLE_STEP_M)
        if self.samples is None:
            self.samples = np.empty((0, 3))
        if self.headings_rad is None and len(self.samples):
            self.headings_rad, self.pitch_rad = headings_and_pitch(self.samples)

    @property
    def found(self) -> bool:
        return self.status == "found"

    @property
    def length_m(self) -> float:
        """Length of the final path, metres (nan if none)."""
        return polyline_length(self.samples) if self.found else float("nan")


class Planner(Protocol):
    """The one planner interface: a name and ``plan(problem) -> PlanResult``."""

    @property
    def name(self) -> str: ...

    def plan(self, problem: PlanningProblem) -> PlanResult: ...
