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

GENERATOR_VERSION = 1
ShapeName = Literal["sphere", "box", "cylinder", "ellipsoid"]
SHAPES: tuple[ShapeName, ...] = ("sphere", "box", "cylinder", "ellipsoid")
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
        return json.loads(json.dumps(d, sort_keys=True))

    def key(self) -> str:
        blob = json.dumps([GENERATOR_VERSION, self.canonical()], sort_keys=True, separators=(",", ":"))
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
    rng = random.Random(f"ftastar-generator/v{GENERATOR_VERSION}/{p.key()}/{int(seed)}/{attempt}")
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


def generate(params: GeneratorParams | dict, seed: int) -> Generated:
    """Generate a world; keeps the :class:`~ftastar.pipeline.Setup` built by the check (for reuse)."""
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
    last: tuple[dict, dict, Any] | None = None
    for attempt in range(p.max_tries):
        body, info = _draw(p, seed, attempt, clearance)
        world = {"size": [_r(v) for v in p.size], "resolution": float(p.resolution), "obstacles": body["obstacles"]}
        terrain = _terrain_section(p)
        if terrain is not None:  # pragma: no cover - hook
            world["terrain"] = terrain
        d = {"name": name, "description": "", "world": world, "start": body["start"], "goal": body["goal"],
             "vehicle": dict(p.vehicle), "planner": {"name": "astar"}}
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
                "occupied_fraction": occ, "astar_length_m": astar_len, "params": p.canonical()}
        last = (d, meta, setup)
        if feasible is not False:
            break
    assert last is not None  # max_tries >= 1
    d, meta, setup = last
    verdict = {True: "feasible", False: "INFEASIBLE", None: "unchecked"}[meta["feasible"]]
    extra = f" (A* path {meta['astar_length_m']:.1f} m)" if meta.get("astar_length_m") is not None else ""
    occ_txt = f", {100 * meta['occupied_fraction']:.1f} % of the voxels blocked" if meta["occupied_fraction"] is not None else ""
    d["description"] = (f"Generated world (ftastar generator v{GENERATOR_VERSION}, seed {seed}, attempt {meta['attempt']}): "
                        f"{meta['n_obstacles']} obstacles{occ_txt}; {verdict}{extra}."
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
    return head + yaml.dump(d, Dumper=_Dumper, sort_keys=False, width=100, allow_unicode=True)
