"""A mission made ready to plan: its scenario, world, vehicle and frame, and its points in metres.

The world is built once for the whole mission (the scenario's world plus the
mission's ``no_go`` zones); every point of the mission is resolved into the local
frame and checked the way a scenario's start and goal are (inside the world, free,
not on land or under the seabed), with errors naming the mission field.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..errors import InputError
from ..pipeline import Setup, limits_of, vehicle_from_spec
from ..planners import PlanningProblem
from ..world.frames import NO_FRAME_HINT, LocalFrame, frame_of
from ..world.scenario import load_scenario, scenario_from_dict
from ..world.world import build_world
from .schema import DEFAULT_PLANNER, MissionSpec

__all__ = ["MissionSetup", "prepare_mission"]


@dataclass
class MissionSetup:
    """The prepared mission: the pipeline's :class:`~ftastar.pipeline.Setup`, frame, planner, start pose."""

    mission: MissionSpec
    setup: Setup
    frame: LocalFrame | None
    planner_name: str
    planner_params: dict
    start_m: np.ndarray
    start_heading_rad: float | None

    @property
    def world(self) -> Any:
        return self.setup.world

    @property
    def surface_z_m(self) -> float:
        """Local z of the sea surface: the frame's, else 0 on a terrain, else the world's top face."""
        if self.frame is not None:
            return float(self.frame.surface_z_m)
        if self.world.terrain is not None:
            return 0.0
        return float(self.world.grid.upper_m[2])

    def resolve(self, spec: Any, fld: str) -> np.ndarray:
        """A mission point (``point`` or ``latlon``) in local metres, checked free; InputError naming ``fld``."""
        if spec.point is not None:
            p, where = np.asarray(spec.point, np.float64), f"{fld}.point"
        else:
            where = f"{fld}.latlon"
            if self.frame is None:
                raise InputError(where, f"lat/lon needs a geographic frame: {NO_FRAME_HINT}")
            lat, lon, depth = spec.latlon
            p = np.asarray(self.frame.from_latlon(lat, lon, depth), np.float64).reshape(3)
        return self.check_point(p, where)

    def check_point(self, p: np.ndarray, fld: str) -> np.ndarray:
        """``p`` if it is a valid place for the vehicle (terrain rules, then free); InputError naming ``fld``."""
        terrain = self.world.terrain
        if terrain is not None:
            probe = SimpleNamespace(start=p, start_latlon=None, goal=p, goal_latlon=None)
            try:
                terrain.resolve_endpoints(probe)
            except InputError as err:
                raise InputError(fld, err.problem) from None
        return self.world.check_endpoint(fld, p)


def _scenario_dict(m: MissionSpec) -> tuple[dict, str | None]:
    """The scenario (as a dict) the mission runs in, and where relative paths in it are resolved."""
    base = Path(m.source_path).parent if m.source_path else Path.cwd()
    if m.scenario is not None:
        ref = Path(m.scenario)
        cand = ref if ref.is_absolute() else base / ref
        sc = load_scenario(cand if cand.is_file() else m.scenario)
        d = sc.model_dump(mode="json")
        return d, sc.source_path
    d = {"name": m.name, "world": dict(m.world or {}), "start": [0.0, 0.0, 0.0], "goal": [0.0, 0.0, 0.0]}
    if m.datum is not None:
        d["datum"] = m.datum
    return d, str(base / "mission.yaml") if m.source_path is None else m.source_path


def prepare_mission(m: MissionSpec, seed: int = 0, max_memory_bytes: int | str | None = "auto") -> MissionSetup:
    """Build the mission's world (scenario + no-go zones), vehicle, frame and start pose.

    Parameters
    ----------
    m : MissionSpec
    seed : int
        Seed of the planning problems (stochastic planners).
    max_memory_bytes : int, "auto" or None
        As :func:`ftastar.pipeline.prepare`.
    """
    from ..world.grid import DEFAULT_MEMORY_FRACTION, available_memory_bytes, process_rss_bytes

    if max_memory_bytes == "auto":
        max_memory_bytes = int(DEFAULT_MEMORY_FRACTION * (available_memory_bytes() + process_rss_bytes()))
    d, source = _scenario_dict(m)
    if m.vehicle is not None:
        d["vehicle"] = m.vehicle
    planner = {"name": m.planner} if isinstance(m.planner, str) else dict(m.planner)
    planner.setdefault("name", DEFAULT_PLANNER)
    name = str(planner.pop("name"))
    d["planner"] = {"name": name, **planner}
    if m.no_go:
        base = Path(m.source_path).parent if m.source_path else Path.cwd()
        extra = []
        for z in m.no_go:
            zd = {k: v for k, v in z.model_dump(mode="json").items() if v is not None}
            if zd.get("geojson") and not Path(zd["geojson"]).is_absolute():
                zd["geojson"] = str(base / zd["geojson"])
            extra.append(zd)
        wd = dict(d["world"])
        wd["obstacles"] = list(wd.get("obstacles") or []) + extra
        d["world"] = wd
    n_scenario_obstacles = len(d["world"].get("obstacles") or []) - len(m.no_go)
    try:
        sc = scenario_from_dict(d, source)
    except InputError as err:
        raise InputError(_mission_field(err.field, n_scenario_obstacles, m), err.problem) from None
    t0 = time.perf_counter()
    vehicle = vehicle_from_spec(sc.vehicle)
    limits = limits_of(vehicle, sc.vehicle)
    base_dir = str(Path(sc.source_path).parent) if sc.source_path else None
    try:
        world = build_world(sc.world, limits.radius_m, sc.vehicle.safety_margin_m, sc.vehicle.conservative_inflation,
                            base_dir=base_dir, storage=sc.world.storage or "auto", scenario=sc)
    except InputError as err:
        raise InputError(_mission_field(err.field, n_scenario_obstacles, m), err.problem) from None
    frame = frame_of(world, sc)
    if max_memory_bytes is not None:
        world.caches.max_memory_bytes = int(max_memory_bytes)
        world.caches.max_state_bytes = max(0, int(max_memory_bytes) - process_rss_bytes())
    problem = PlanningProblem(world, np.zeros(3), np.zeros(3), limits, m.name, seed)
    timings = dict(world.timings)
    timings["world_total_s"] = time.perf_counter() - t0
    setup = Setup(sc, world, vehicle, limits, problem, timings, None)
    ms = MissionSetup(m, setup, frame, name, planner, np.zeros(3), None)
    ms.start_m = ms.resolve(m.start, "start")
    problem.start_m = problem.goal_m = ms.start_m
    if sc.currents is not None:
        from ..pipeline import scenario_current

        setup.current = problem.current = scenario_current(sc, world, problem)
    if m.start.bearing_deg is not None:
        ms.start_heading_rad = math.radians(90.0 - m.start.bearing_deg)
    return ms


def _mission_field(fld: str, n_scenario: int, m: MissionSpec) -> str:
    """A scenario field as the mission names it (``world.obstacles[k]`` of a no-go zone -> ``no_go[j]``)."""
    prefix = "world.obstacles["
    if m.no_go and fld.startswith(prefix):
        k = int(fld[len(prefix):fld.index("]")])
        if k >= n_scenario:
            return f"no_go[{k - n_scenario}]" + fld[fld.index("]") + 1:]
    return fld
