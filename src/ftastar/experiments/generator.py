"""Seeded random worlds of controllable difficulty, for robustness studies.

``generate_scenario(params, seed)`` returns an ordinary
:class:`~ftastar.world.scenario.Scenario` (``ftastar plan`` accepts the YAML
written by :func:`scenario_yaml`).  Everything is a pure function of
``(GENERATOR_VERSION, params, seed)``: the same triple gives the same obstacles,
endpoints, name, description and YAML text, byte for byte, on any machine
(Python's :class:`random.Random` seeded from a string, coordinates rounded to
0.1 m; no numpy random streams, whose algorithms may change between releases).
Bump :data:`GENERATOR_VERSION` whenever the output for some input changes.

Layout: the start lies near the ``x = 0`` face and the goal near the ``x = X``
face (``endpoint_margin_m`` from the walls, the climb between them at most
``max_climb_deg``); obstacles (spheres, boxes, vertical cylinders standing on the
floor, ellipsoids, mixed by ``shapes`` weights) are scattered uniformly, or --
the ``clutter`` fraction of them -- close to the start and the goal.  No obstacle
comes within ``endpoint_clearance_m`` of an endpoint (default: the vehicle's
inflation radius plus a voxel), so the endpoints are always valid.

Feasibility (``check: astar``, the default): the world is built and our A*
searched from start to goal; if there is no path the draw is repeated (a fresh
attempt stream) up to ``max_tries`` times, and the last world is returned
*flagged* infeasible (``feasible: false`` in its metadata).  ``check: endpoints``
only validates the endpoints, ``none`` skips building the world altogether.

Metadata travels in the scenario's ``description`` (the scenario schema has no
free-form field): a human sentence followed by ``meta: {json}``;
:func:`generator_metadata` parses it back.

Currents (``current``: ``none`` | ``uniform`` | ``shear`` | ``double-gyre`` | ``jet``;
``current_ratio``: the field's peak speed over the world as a fraction of the vehicle's
cruise speed): the scenario gets a ``currents:`` section scaled to the world
(:func:`current_section`).  The obstacles, endpoints and feasibility check do not depend on
the current options -- the same seed gives the same obstacle world for every current type and
strength, so studies compare planners on paired worlds -- and with ``current: none`` (the
default) every file, key and hash is what it was before the option existed.

Map errors (``map_error``: a :class:`~ftastar.experiments.map_error.MapErrorSpec`;
``map_error_seed``, default the world's seed): the drawn, checked world becomes the scenario's
``truth:`` and the written ``world:`` a wrong prior map (:func:`apply_map_error`); the report is
stored in the metadata (``map_error``).  Like the current options they are left out of the
geometry's seed, and unset they leave every file, key and hash as before.

Terrain: ``terrain: off`` is the only choice for now; :func:`_terrain_section`
is the hook where a generated seabed will plug in.
"""

from __future__ import annotations

import hashlib
import json
import math
import random
from dataclasses import dataclass, replace
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import InputError
from ..world.obstacles import Box, Cylinder, Ellipsoid, Obstacle, Sphere
from .map_error import MapErrorSpec, apply_map_error

GENERATOR_VERSION = 1
ShapeName = Literal["sphere", "box", "cylinder", "ellipsoid"]
SHAPES: tuple[ShapeName, ...] = ("sphere", "box", "cylinder", "ellipsoid")
CurrentName = Literal["none", "uniform", "shear", "double-gyre", "jet"]
#: the current types a generated world may have (``none``: still water, no ``currents:`` section)
CURRENTS: tuple[CurrentName, ...] = ("none", "uniform", "shear", "double-gyre", "jet")
#: the parameters that only shape the current (left out of the geometry's seed, and of every key when none)
_CURRENT_KEYS = ("current", "current_ratio")
#: the parameters that only make the prior map wrong (left out of the geometry's seed, and of every key when unset)
_MAP_ERROR_KEYS = ("map_error", "map_error_seed")
_META_MARK = " meta: "


class GeneratorParams(BaseModel):
    """Knobs of :func:`generate_scenario` (all lengths in metres)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    size: tuple[float, float, float] = (120.0, 120.0, 60.0)
    resolution: float = Field(default=1.0, gt=0)
    obstacles: int = Field(default=8, ge=0, le=100_000)
    density: float | None = Field(default=None, ge=0, le=0.6)
    """Target obstacle volume / world volume (overlaps counted twice); when set it
    decides the obstacle count and ``obstacles`` is ignored."""
    size_range: tuple[float, float] = (4.0, 14.0)
    """Range of an obstacle's characteristic half-extent (radius, half side, semi-axis)."""
    shapes: dict[ShapeName, float] = Field(
        default_factory=lambda: {s: 1.0 for s in SHAPES})
    clutter: float = Field(default=0.0, ge=0, le=1)
    """Fraction of the obstacles placed near the start and the goal (half each)."""
    clutter_radius_m: float = Field(default=20.0, gt=0)
    endpoint_margin_m: float = Field(default=15.0, ge=0)
    endpoint_clearance_m: float | None = Field(default=None, ge=0)
    max_climb_deg: float = Field(default=8.0, ge=0, lt=90)
    check: Literal["astar", "endpoints", "none"] = "astar"
    max_tries: int = Field(default=10, ge=1, le=1000)
    vehicle: dict[str, Any] = Field(default_factory=lambda: {"model": "px210"})
    terrain: Literal["off"] = "off"
    current: CurrentName = "none"
    """The generated world's current (:func:`current_section`); ``none``: still water."""
    current_ratio: float | None = Field(default=None, ge=0, le=100)
    """The current's peak speed over the world as a fraction of the vehicle's cruise speed
    (required with a current, refused without one)."""
    map_error: MapErrorSpec | None = None
    """Make the written ``world:`` a wrong prior map and add ``truth:`` (:mod:`ftastar.experiments.map_error`)."""
    map_error_seed: int | None = Field(default=None, ge=0)
    """Seed of the map error's draw (default: the world's seed)."""
    boundary_field: bool = False
    """Write ``world.boundary_field: true`` (the faces repel in the safety field, D26); the geometry is the same."""
    name: str | None = None

    @field_validator("size")
    @classmethod
    def _size(cls, v):
        if any(not math.isfinite(s) or s <= 0 for s in v):
            raise ValueError(f"every size must be > 0 (got {list(v)})")
        return v

    @field_validator("size_range")
    @classmethod
    def _range(cls, v):
        lo, hi = v
        if not (0 < lo <= hi) or not math.isfinite(hi):
            raise ValueError(f"must be [lo, hi] with 0 < lo <= hi (got {list(v)})")
        return v

    @field_validator("shapes")
    @classmethod
    def _shapes(cls, v):
        if any(w < 0 or not math.isfinite(w) for w in v.values()) or sum(v.values()) <= 0:
            raise ValueError(f"weights must be >= 0 with a positive sum (got {dict(v)})")
        return v

    @field_validator("current_ratio")
    @classmethod
    def _ratio(cls, v):
        if v is not None and not math.isfinite(v):
            raise ValueError(f"must be a finite number >= 0 (got {v})")
        return v

    @model_validator(mode="after")
    def _current_given(self):
        if self.current == "none" and self.current_ratio is not None:
            raise ValueError("current_ratio needs a current type (current is none); "
                             f"allowed: {', '.join(c for c in CURRENTS if c != 'none')}")
        if self.current != "none" and self.current_ratio is None:
            raise ValueError(f"current {self.current!r} needs current_ratio (its peak speed / the vehicle's "
                             "cruise speed, >= 0)")
        return self

    @model_validator(mode="after")
    def _room(self):
        X, Y, _Z = self.size
        m = self.endpoint_margin_m
        if 2 * m >= min(X, Y):  # vertically the endpoints fall back to mid-depth
            raise ValueError(f"endpoint_margin_m={m} leaves no room in a {list(self.size)} m world")
        return self

    def canonical(self) -> dict:
        """All parameters (defaults included) as plain JSON types, keys sorted."""
        d = self.model_dump(mode="json")
        d["shapes"] = {k: float(d["shapes"][k]) for k in sorted(d["shapes"])}
        if self.current == "none":  # still water: the parameters (and keys) of before currents existed
            for k in _CURRENT_KEYS:
                d.pop(k)
        if self.map_error is None:  # a right map: the parameters (and keys) of before map errors existed
            for k in _MAP_ERROR_KEYS:
                d.pop(k)
        if not self.boundary_field:  # the parameters (and keys) of before the option existed
            d.pop("boundary_field")
        return json.loads(json.dumps(d, sort_keys=True))

    def key(self) -> str:
        """Identity of the parameters (12 hex digits): version + :meth:`canonical`."""
        return _hash_key(self.canonical())

    def geometry_key(self) -> str:
        """Identity of what draws the obstacles and endpoints: :meth:`key` without the current options."""
        d = self.canonical()
        for k in _CURRENT_KEYS + _MAP_ERROR_KEYS + ("boundary_field",):
            d.pop(k, None)
        return _hash_key(d)


def _hash_key(canonical: dict) -> str:
    blob = json.dumps([GENERATOR_VERSION, canonical], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def params_from_dict(d: dict | None, field: str = "generate") -> GeneratorParams:
    """Validate generator parameters, turning pydantic errors into one-line InputErrors."""
    try:
        return GeneratorParams.model_validate(d or {})
    except ValidationError as err:
        e = err.errors()[0]
        loc = ".".join(str(p) for p in e["loc"])
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"].removeprefix("Value error, ")
        if e["type"] not in ("extra_forbidden", "missing") and not isinstance(e.get("input"), dict):
            msg += f" (got {e.get('input')!r})"
        raise InputError(f"{field}.{loc}" if loc else field, msg) from None


def source_key(params: GeneratorParams, seed: int) -> str:
    """Identity of a generated world before it is generated: version, parameters, seed."""
    return f"gen:v{GENERATOR_VERSION}:{params.key()}:{int(seed)}"


# ------------------------------------------------------------------ drawing
def _r(x: float) -> float:
    v = round(float(x), 1)
    return 0.0 if v == 0 else v  # no "-0.0" in the YAML


def _vehicle_inflation(params: GeneratorParams) -> float:
    from ..pipeline import limits_of, vehicle_from_spec
    from ..world.grid import VoxelGrid
    from ..world.scenario import VehicleSpec
    from ..world.world import inflation_radius

    spec = VehicleSpec(**params.vehicle)
    lim = limits_of(vehicle_from_spec(spec), spec)
    grid = VoxelGrid.from_size(params.size, (params.resolution,) * 3)
    return inflation_radius(lim.radius_m, spec.safety_margin_m, grid, spec.conservative_inflation)


def _endpoints(rng: random.Random, p: GeneratorParams) -> tuple[list[float], list[float]]:
    X, Y, Z = p.size
    m = p.endpoint_margin_m
    band = max(0.1 * X, 1.0)
    zlo, zhi = max(m, 0.35 * Z), min(Z - m, 0.65 * Z)
    if zhi < zlo:
        zlo = zhi = 0.5 * Z
    s = [rng.uniform(m, min(m + band, X / 2)), rng.uniform(m, Y - m), rng.uniform(zlo, zhi)]
    g = [rng.uniform(max(X - m - band, X / 2), X - m), rng.uniform(m, Y - m), rng.uniform(zlo, zhi)]
    dxy = math.hypot(g[0] - s[0], g[1] - s[1])
    climb = math.tan(math.radians(p.max_climb_deg)) * dxy
    g[2] = min(max(g[2], s[2] - climb), s[2] + climb)
    return [_r(v) for v in s], [_r(v) for v in g]


def _unit(rng: random.Random) -> tuple[float, float, float]:
    z = rng.uniform(-1.0, 1.0)
    t = rng.uniform(0.0, 2 * math.pi)
    r = math.sqrt(max(0.0, 1 - z * z))
    return r * math.cos(t), r * math.sin(t), z


def _shape(rng: random.Random, p: GeneratorParams, kind: str, c: list[float]) -> tuple[Obstacle, float]:
    """Draw one obstacle of ``kind`` around ``c``; returns it and the volume it counts towards the density."""
    lo, hi = p.size_range
    Z = p.size[2]
    ob: Obstacle
    if kind == "sphere":
        ob = Sphere((_r(c[0]), _r(c[1]), _r(c[2])), _r(max(rng.uniform(lo, hi), 0.1)))
    elif kind == "box":
        h = [rng.uniform(lo, hi) for _ in range(3)]
        mn = [_r(c[i] - h[i]) for i in range(3)]
        mx = [max(_r(c[i] + h[i]), mn[i] + 0.1) for i in range(3)]
        ob = Box((mn[0], mn[1], mn[2]), (mx[0], mx[1], mx[2]))
    elif kind == "cylinder":  # a column standing on the floor, its foot 1 m below it
        top = _r(rng.uniform(0.3, 1.0) * Z)
        column = Cylinder((_r(c[0]), _r(c[1])), _r(max(rng.uniform(lo, hi), 0.1)), 0.0, max(top, 0.1))
        # the density counts the column above the floor, not the buried foot
        return replace(column, z_min=_r(-1.0)), column.volume_m3()
    else:
        radii = [_r(max(rng.uniform(lo, hi), 0.1)) for _ in range(3)]
        ob = Ellipsoid((_r(c[0]), _r(c[1]), _r(c[2])), (radii[0], radii[1], radii[2]))
    return ob, ob.volume_m3()


def _clearance(ob: Obstacle, pts: list[list[float]]) -> float:
    """Smallest signed distance from the points to the obstacle, metres."""
    import numpy as np

    P = np.asarray(pts, dtype=float)
    return float(np.min(ob.signed_distance(P[:, 0], P[:, 1], P[:, 2])))


def _draw(p: GeneratorParams, seed: int, attempt: int, clearance: float) -> tuple[dict, dict]:
    rng = random.Random(f"ftastar-generator/v{GENERATOR_VERSION}/{p.geometry_key()}/{int(seed)}/{attempt}")
    X, Y, Z = p.size
    start, goal = _endpoints(rng, p)
    kinds = sorted(p.shapes)
    weights = [p.shapes[k] for k in kinds]
    target_vol = p.density * X * Y * Z if p.density is not None else None
    n_target = p.obstacles if target_vol is None else 100_000
    obstacles: list[dict] = []
    vol = 0.0
    rejected = 0
    i = 0
    max_rejected = 50 * (n_target if target_vol is None else 1000)  # give up on an over-full box
    while len(obstacles) < n_target and (target_vol is None or vol < target_vol) and rejected < max_rejected:
        kind = rng.choices(kinds, weights)[0]
        near = rng.random() < p.clutter
        if near:
            e = start if (i % 2 == 0) else goal
            u = _unit(rng)
            d = rng.uniform(clearance + p.size_range[0], clearance + p.clutter_radius_m + p.size_range[1])
            c = [min(max(e[k] + d * u[k], 0.0), (X, Y, Z)[k]) for k in range(3)]
        else:
            c = [rng.uniform(0.0, X), rng.uniform(0.0, Y), rng.uniform(0.0, Z)]
        ob, ob_vol = _shape(rng, p, kind, c)
        if _clearance(ob, [start, goal]) < clearance:
            rejected += 1
            continue
        obstacles.append(ob.to_spec())
        vol += ob_vol
        i += 1
    info = {"n_obstacles": len(obstacles), "obstacle_volume_fraction": round(vol / (X * Y * Z), 5),
            "rejected_draws": rejected}
    return {"start": start, "goal": goal, "obstacles": obstacles}, info


def _cruise_speed(params: GeneratorParams) -> float:
    """The generated vehicle's cruise (through-water) speed, m/s."""
    from ..pipeline import limits_of, vehicle_from_spec
    from ..world.scenario import VehicleSpec

    spec = VehicleSpec(**params.vehicle)
    return float(limits_of(vehicle_from_spec(spec), spec).cruise_speed_m_s)


def _speed(x: float) -> float:
    v = round(float(x), 4)  # m/s (or 1/s for a shear rate after scaling): 0.1 mm/s
    return 0.0 if v == 0 else v


#: the double gyre's oscillation: epsilon of Shadden et al.'s benchmark, period in straight crossings of the box
GYRE_EPSILON = 0.1
GYRE_PERIOD_CROSSINGS = 5.0


def current_section(p: GeneratorParams, start: list[float], goal: list[float], rng: random.Random,
                    cruise_m_s: float) -> dict | None:
    """The ``currents:`` spec of a generated world (None for ``current: none``).

    The field is horizontal, the same at every depth, and its peak speed over the
    world's box is ``current_ratio x cruise_m_s`` (to 0.1 mm/s):

    * ``uniform``: ``velocity`` at 30..150 degrees (drawn, either side) from the start-goal
      heading: a cross-current with a following or opposing component;
    * ``shear``: ``u = rate (y - Y/2)`` along +x or -x (drawn), zero mid-world and the peak at
      the north and south walls -- Zermelo's flow, the start-goal line runs along x;
    * ``double-gyre``: the gyres over the world's x-y box (Shadden et al. 2005, epsilon
      :data:`GYRE_EPSILON`, period :data:`GYRE_PERIOD_CROSSINGS` x the time to cross the box
      along x at cruise, to 10 s), ``max_speed_m_s`` set so the peak over a period is the target;
    * ``jet``: a Gaussian jet flowing along +y or -y (drawn) across the start-goal line,
      centred at 0.35..0.65 X, full width at half maximum 0.15..0.3 X (drawn).

    Parameters
    ----------
    p : GeneratorParams
        The generator parameters (``current``, ``current_ratio``, ``size``).
    start, goal : list of 3 floats
        The drawn endpoints (metres).
    rng : random.Random
        The current's own stream (the obstacles' draws are not disturbed).
    cruise_m_s : float
        The vehicle's cruise speed (m/s).

    Returns
    -------
    dict or None
        The scenario's ``currents`` value.
    """
    if p.current == "none":
        return None
    assert p.current_ratio is not None  # GeneratorParams requires it with a current
    X, Y, _Z = p.size
    peak = float(p.current_ratio) * cruise_m_s
    if p.current == "uniform":
        heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
        ang = heading + rng.choice((-1.0, 1.0)) * math.radians(rng.uniform(30.0, 150.0))
        return {"type": "uniform", "velocity": [_speed(peak * math.cos(ang)), _speed(peak * math.sin(ang)), 0.0]}
    if p.current == "shear":
        sign = rng.choice((-1.0, 1.0))
        return {"type": "shear", "rate": round(2.0 * peak / Y, 8) + 0.0, "axis": "y", "origin": _r(Y / 2),
                "direction": [sign, 0.0, 0.0]}
    if p.current == "double-gyre":
        import numpy as np

        from ..currents.models import DoubleGyre

        period = max(10.0, round(GYRE_PERIOD_CROSSINGS * X / cruise_m_s / 10.0) * 10.0)
        unit = DoubleGyre((X, Y), (0.0, 0.0), 1.0, GYRE_EPSILON, 2 * math.pi / period)
        scale = unit.speed_bound_m_s(np.zeros(3), np.asarray(p.size, float))
        return {"type": "double-gyre", "max_speed_m_s": _speed(peak / scale), "epsilon": GYRE_EPSILON,
                "period_s": period, "size": [_r(X), _r(Y)], "origin": [0.0, 0.0]}
    sign = rng.choice((-1.0, 1.0))
    return {"type": "jet", "axis": "x", "center": _r(rng.uniform(0.35, 0.65) * X),
            "width_m": _r(rng.uniform(0.15, 0.3) * X), "max_speed_m_s": _speed(peak),
            "direction": [0.0, sign, 0.0], "profile": "gaussian"}


def _terrain_section(p: GeneratorParams, rng: random.Random | None = None) -> dict | None:
    """Hook for generated seabeds: returns the scenario's ``world.terrain`` section (None = off)."""
    return None


# ------------------------------------------------------------------ public API
@dataclass
class Generated:
    """A generated scenario plus, when it was checked, the setup built for the check."""

    scenario: Any
    meta: dict
    setup: Any = None


def generate(params: GeneratorParams | dict, seed: int, strict_map_error: bool = False) -> Generated:
    """Generate a world; keeps the :class:`~ftastar.pipeline.Setup` built by the check (for reuse).

    A map error (``params.map_error``) that cannot keep the endpoints free flags the world
    infeasible (``feasible: false`` with the reason; sweeps record it so), or with
    ``strict_map_error`` raises the :class:`~ftastar.errors.InputError` (``generate --map-error``).
    """
    from ..pipeline import prepare
    from ..planners import make_planner
    from ..world.scenario import scenario_from_dict

    p = params if isinstance(params, GeneratorParams) else params_from_dict(params)
    seed = int(seed)
    if p.check != "none":
        # a world the machine cannot build is a resource error, not an infeasible world
        from ..world.grid import VoxelGrid, check_memory

        check_memory(VoxelGrid.from_size(p.size, (p.resolution,) * 3, field="size"), "size")
    clearance = p.endpoint_clearance_m
    if clearance is None:
        clearance = _vehicle_inflation(p) + p.resolution
    name = p.name or f"gen-{p.key()[:8]}-s{seed}"
    cruise = _cruise_speed(p) if p.current != "none" else None
    last: tuple[dict, dict, Any] | None = None
    for attempt in range(p.max_tries):
        body, info = _draw(p, seed, attempt, clearance)
        world = {"size": [_r(v) for v in p.size], "resolution": float(p.resolution), "obstacles": body["obstacles"]}
        if p.boundary_field:
            world["boundary_field"] = True
        terrain = _terrain_section(p)
        if terrain is not None:  # pragma: no cover - hook
            world["terrain"] = terrain
        d = {"name": name, "description": "", "world": world, "start": body["start"], "goal": body["goal"],
             "vehicle": dict(p.vehicle), "planner": {"name": "astar"}}
        current_info: dict = {}
        if cruise is not None:
            crng = random.Random(f"ftastar-generator/v{GENERATOR_VERSION}/{p.key()}/{seed}/{attempt}/current")
            d["currents"] = current_section(p, body["start"], body["goal"], crng, cruise)
            current_info = {"current": {"type": p.current, "ratio": p.current_ratio, "cruise_m_s": round(cruise, 4),
                                        "peak_m_s": round(float(p.current_ratio or 0.0) * cruise, 4)}}
        sc = scenario_from_dict(d)
        feasible: bool | None = None
        setup = None
        reason = ""
        astar_len = None
        occ = None
        if p.check != "none":
            try:
                setup = prepare(sc)
            except InputError as err:
                feasible, reason = False, str(err)
            else:
                import numpy as np

                from ..world.grid import VoxelGrid

                occ = round(float(np.mean(VoxelGrid.interior(setup.world.blocked_raw))), 5)
                if p.check == "astar":
                    res = make_planner("astar").plan(setup.problem)
                    feasible = res.found
                    if res.found:
                        astar_len = round(float(res.length_m), 3)
                    else:
                        reason = f"A* found no path ({res.status}: {res.message})"
                else:
                    feasible = True
        meta = {"generator_version": GENERATOR_VERSION, "seed": seed, "attempt": attempt, "check": p.check,
                "feasible": feasible, "reason": reason or None, **{k: v for k, v in info.items() if v is not None},
                "occupied_fraction": occ, "astar_length_m": astar_len, "params": p.canonical(), **current_info}
        last = (d, meta, setup)
        if feasible is not False:
            break
    assert last is not None  # max_tries >= 1
    d, meta, setup = last
    err_txt = ""
    if p.map_error is not None and meta["feasible"] is not False:
        # the drawn (checked) world is the truth; the written world: is the wrong prior map
        me_seed = seed if p.map_error_seed is None else int(p.map_error_seed)
        try:
            d, report = apply_map_error(d, p.map_error, me_seed)
        except InputError as err:
            if strict_map_error:
                raise
            meta.update(feasible=False, reason=str(err))
            setup = None
            err_txt = "; map error not applied"
        else:
            rep = report.as_dict()
            rep.pop("spec")
            meta["map_error"] = rep
            setup = None  # built on the truth: the prior is another world
            err_txt = (f"; prior map: {rep['n_dropped']} dropped, {rep['n_shifted']} shifted, "
                       f"{rep['n_scaled']} scaled, {rep['n_unseen']} unseen")
    verdict = {True: "feasible", False: "INFEASIBLE", None: "unchecked"}[meta["feasible"]]
    extra = f" (A* path {meta['astar_length_m']:.1f} m)" if meta.get("astar_length_m") is not None else ""
    occ_txt = f", {100 * meta['occupied_fraction']:.1f} % of the voxels blocked" if meta["occupied_fraction"] is not None else ""
    cur = meta.get("current")
    cur_txt = (f"; {cur['type']} current peaking at {cur['ratio']:g} x cruise ({cur['peak_m_s']:.2f} m/s)"
               if cur is not None else "")
    d["description"] = (f"Generated world (ftastar generator v{GENERATOR_VERSION}, seed {seed}, attempt {meta['attempt']}): "
                        f"{meta['n_obstacles']} obstacles{occ_txt}{cur_txt}{err_txt}; {verdict}{extra}."
                        f"{_META_MARK}{json.dumps(meta, sort_keys=True, separators=(',', ':'))}")
    sc = scenario_from_dict(d)
    if setup is not None:
        setup.scenario = sc
    return Generated(sc, meta, setup)


def generate_scenario(params: GeneratorParams | dict, seed: int):
    """A seeded random :class:`~ftastar.world.scenario.Scenario` (see the module docs)."""
    return generate(params, seed).scenario


def generator_metadata(scenario) -> dict | None:
    """The generator metadata stored in a generated scenario's description (None if not generated)."""
    desc = getattr(scenario, "description", "") or ""
    if _META_MARK not in desc:
        return None
    try:
        return json.loads(desc.split(_META_MARK, 1)[1])
    except ValueError:
        return None


class _Dumper(yaml.SafeDumper):
    pass


def _flow_list(dumper, data):
    flow = all(not isinstance(v, (list, dict)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


def _flow_dict(dumper, data):
    flow = all(not isinstance(v, (list, dict)) or (isinstance(v, list) and all(not isinstance(x, (list, dict)) for x in v))
               for v in data.values())
    return dumper.represent_mapping("tag:yaml.org,2002:map", data, flow_style=flow)


_Dumper.add_representer(list, _flow_list)
_Dumper.add_representer(dict, _flow_dict)


def scenario_yaml(scenario) -> str:
    """Deterministic YAML text of a scenario (``ftastar plan`` reads it back unchanged)."""
    d = scenario.model_dump(mode="json", exclude_defaults=False)
    meta = generator_metadata(scenario)
    head = ""
    if meta is not None:
        head = (f"# Generated by ftastar (generator v{meta['generator_version']}, seed {meta['seed']}); the same\n"
                f"# generator version, parameters (see description) and seed reproduce this file byte for byte.\n")
    # drop defaults a reader would find noisy, keep the world/vehicle explicit
    for k in ("start_latlon", "goal_latlon", "start_heading_deg", "goal_heading_deg"):
        if d.get(k) is None:
            d.pop(k, None)
    w = d["world"]
    for k in ("voxel_map", "terrain", "storage"):
        if w.get(k) is None:
            w.pop(k, None)
    if not w.get("boundary_field"):
        w.pop("boundary_field", None)
    t = d.get("truth")
    if isinstance(t, dict):  # only what the truth sets (the rest is the prior's)
        for k in [k for k, v in t.items() if v is None]:
            t.pop(k)
    return head + yaml.dump(d, Dumper=_Dumper, sort_keys=False, width=100, allow_unicode=True)
