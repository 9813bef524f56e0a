"""Scenario files: YAML validated with pydantic.

A scenario names a world (box, resolution, obstacles, optional voxel map or
seabed terrain), a start and a goal in metres, and optionally a vehicle and a
planner section.  Unknown keys are errors.  Validation errors are turned into
:class:`~ftastar.errors.InputError` naming the field, e.g.
``world.obstacles[2].radius: must be > 0 (got -3.0)``.
"""

from __future__ import annotations

import hashlib
import json
import math
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_serializer, model_validator

from ..currents.spec import BRANCH_NAMES, CURRENT_TYPES, CurrentsValue, check_departure_time
from ..errors import InputError
from ..formatting import clip_message
from ..schema_checks import positive_sizes
from ..yaml_io import load_yaml_file
from .geo_spec import GEO_TYPES, CircleSpec, HazardSpec, PolygonSpec
from .goal_region import GoalRegionSpec

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _finite(v, name="value"):
    vals = v if isinstance(v, (tuple, list)) else (v,)
    for x in vals:
        if x is None:
            continue
        if not math.isfinite(float(x)):
            raise ValueError(f"must be finite (got {x})")
    return v


class SphereSpec(_Strict):
    type: Literal["sphere"]
    center: Vec3
    radius: float = Field(gt=0)
    _c = field_validator("center", "radius")(_finite)


class BoxSpec(_Strict):
    type: Literal["box"]
    min: Vec3
    max: Vec3
    _c = field_validator("min", "max")(_finite)

    @model_validator(mode="after")
    def _order(self):
        if any(hi <= lo for lo, hi in zip(self.min, self.max)):
            raise ValueError(f"max must exceed min on every axis (min={list(self.min)}, max={list(self.max)})")
        return self


class CylinderSpec(_Strict):
    """Vertical cylinder: ``center`` is (x, y); it spans ``z_min``..``z_max``."""

    type: Literal["cylinder"]
    center: Vec2
    radius: float = Field(gt=0)
    z_min: float
    z_max: float
    _c = field_validator("center", "radius", "z_min", "z_max")(_finite)

    @model_validator(mode="after")
    def _order(self):
        if self.z_max <= self.z_min:
            raise ValueError(f"z_max must exceed z_min (z_min={self.z_min}, z_max={self.z_max})")
        return self


class EllipsoidSpec(_Strict):
    type: Literal["ellipsoid"]
    center: Vec3
    radii: Vec3
    _c = field_validator("center", "radii")(_finite)

    @field_validator("radii")
    @classmethod
    def _pos(cls, v):
        if any(r <= 0 for r in v):
            raise ValueError(f"every radius must be > 0 (got {list(v)})")
        return v


ObstacleSpec = Annotated[SphereSpec | BoxSpec | CylinderSpec | EllipsoidSpec | PolygonSpec | CircleSpec | HazardSpec,
                         Field(discriminator="type")]


class TerrainSpec(_Strict):
    """Seabed terrain (see :mod:`ftastar.world.terrain` and docs/terrain.md).

    ``source`` is ``topobathy`` (matplotlib's bundled sample) or a file (.nc,
    .tif/.tiff, .npz, .npy; relative to the scenario file).  ``region`` is
    ``[lon_min, lon_max, lat_min, lat_max]`` degrees.  The vehicle keeps at least
    ``min_altitude_m`` above the seabed (plus its radius and safety margin), stays
    between ``min_depth_m`` and ``max_depth_m``; ``cell_size_m`` is the sample
    spacing of coordinate-less arrays; ``land_value`` is a fill value meaning land
    (``topobathy`` uses -1).
    """

    source: str = Field(min_length=1)
    region: tuple[float, float, float, float] | None = None  # lon_min, lon_max, lat_min, lat_max (deg)
    variable: str | None = None
    min_altitude_m: float = Field(default=5.0, ge=0)
    max_depth_m: float | None = Field(default=None, gt=0)
    min_depth_m: float | None = Field(default=None, ge=0)
    cell_size_m: float | None = Field(default=None, gt=0)
    land_value: float | None = None
    _c = field_validator("region", "min_altitude_m", "max_depth_m", "min_depth_m", "cell_size_m", "land_value")(_finite)

    @field_validator("region")
    @classmethod
    def _region(cls, v):
        if v is None:
            return v
        lon0, lon1, lat0, lat1 = v
        if not (-90.0 <= lat0 < lat1 <= 90.0):
            raise ValueError(f"must be [lon_min, lon_max, lat_min, lat_max] with -90 <= lat_min < lat_max <= 90 (got {list(v)})")
        if not (-180.0 <= lon0 < lon1 <= 360.0) or lon1 - lon0 > 360.0:
            raise ValueError("must be [lon_min, lon_max, lat_min, lat_max] with -180 <= lon_min < lon_max <= 360 "
                             f"(got {list(v)})")
        return v

    @model_validator(mode="after")
    def _depths(self):
        if self.max_depth_m is not None and self.min_depth_m is not None and self.max_depth_m <= self.min_depth_m:
            raise ValueError(f"max_depth_m ({self.max_depth_m}) must exceed min_depth_m ({self.min_depth_m})")
        return self


class WorldSpec(_Strict):
    size: Vec3 | None = None
    origin: Vec3 = (0.0, 0.0, 0.0)
    resolution: float | Vec3 = 1.0
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    voxel_map: str | None = None
    terrain: TerrainSpec | None = None
    storage: Literal["auto", "sparse", "dense"] | None = None  # None = auto (docs/architecture.md)
    #: the world's six faces repel like an obstacle surface in the safety field (not in the occupancy; D26)
    boundary_field: bool = False
    _c = field_validator("size", "origin", "resolution")(_finite)

    _size = field_validator("size")(positive_sizes)

    @field_validator("resolution")
    @classmethod
    def _res(cls, v):
        vals = v if isinstance(v, tuple) else (v,)
        if any(r <= 0 for r in vals):
            raise ValueError(f"must be > 0 (got {v})")
        return v

    @model_validator(mode="after")
    def _need_size(self):
        if self.size is None and self.voxel_map is None and self.terrain is None:
            raise ValueError("give 'size' ([X, Y, Z] metres), a 'voxel_map' or a 'terrain'")
        return self

    @property
    def resolution_xyz(self) -> Vec3:
        r = self.resolution
        return r if isinstance(r, tuple) else (r, r, r)

    @model_serializer(mode="wrap")
    def _drop_default_boundary(self, handler):
        """``boundary_field: false`` is left out of dumps: older files and hashes stay the same."""
        d = handler(self)
        if isinstance(d, dict) and not d.get("boundary_field"):
            d.pop("boundary_field", None)
        return d


class TruthSpec(_Strict):
    """The real world beside ``world:`` (the vehicle's prior map); :mod:`ftastar.world.truth` builds it.

    Defined here, next to the obstacle and terrain specs it reuses (``world.truth`` imports this
    module, so the schema cannot live there without an import cycle); re-exported as
    ``ftastar.world.truth.TruthSpec``.  ``obstacles`` are the real obstacles (same specs as
    ``world.obstacles``); ``terrain`` the real seabed (None: the prior's); ``currents`` the real
    currents (None: the prior's).  ``size``/``origin``/``resolution`` may be given only equal to the
    prior's: the truth is the same area at the same resolution (docs/replanning-maps.md).
    """

    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    terrain: TerrainSpec | None = None
    currents: CurrentsValue | None = None
    size: Vec3 | None = None
    origin: Vec3 | None = None
    resolution: float | Vec3 | None = None
    _c = field_validator("size", "origin", "resolution")(_finite)


def _same(a, b) -> bool:
    return len(a) == len(b) and all(abs(float(x) - float(y)) <= 1e-9 * max(1.0, abs(float(x))) for x, y in zip(a, b))


def check_truth_grid(world: WorldSpec, truth: TruthSpec) -> None:
    """Refuse a ``truth:`` whose size, origin or resolution differs from the prior ``world:``'s.

    Raises
    ------
    InputError
        ``truth.size`` / ``truth.origin`` / ``truth.resolution``: what the prior has and what was given.
    """
    res = truth.resolution
    checks = [("size", truth.size, world.size),
              ("origin", truth.origin, world.origin),
              ("resolution", None if res is None else (res if isinstance(res, tuple) else (res, res, res)),
               world.resolution_xyz)]
    for key, got, want in checks:
        if got is None:
            continue
        if want is None:  # only size: the prior's voxel map or seabed sets its extent
            raise InputError("truth.size", "not used here: the prior's voxel map or terrain sets the extent (the truth "
                                           "is the same area at the same resolution); remove it")
        if _same(got, want):
            continue
        shown = want if key != "resolution" else world.resolution
        raise InputError(f"truth.{key}", f"must match world.{key} {_listed(shown)} (the truth is the same area at "
                                         f"the same resolution); got {_listed(getattr(truth, key))}")


def _listed(v) -> str:
    if v is None:
        return "(not given)"
    return "[" + ", ".join(f"{float(x):g}" for x in v) + "]" if isinstance(v, tuple) else f"{float(v):g}"


class VehicleSpec(BaseModel):
    """Vehicle selection and overrides.  ``model`` picks a vehicle; other keys
    override its parameters (validated by the vehicle factory)."""

    model_config = ConfigDict(extra="allow", frozen=True)
    model: str = "px210"
    safety_margin_m: float = Field(default=1.0, ge=0)
    conservative_inflation: bool = True
    # planning margins on the derived limits, so the autopilot keeps authority in reserve
    turn_radius_margin: float = Field(default=1.25, ge=1.0)
    pitch_margin: float = Field(default=0.8, gt=0, le=1.0)


class DatumSpec(_Strict):
    """The local origin's geographic position (docs/frames.md): ``lat``, ``lon`` degrees (WGS84);
    ``surface_z_m`` the local z of the sea surface (default: the world's top face)."""

    lat: float = Field(gt=-90, lt=90)
    lon: float = Field(ge=-180, le=360)
    surface_z_m: float | None = None
    _c = field_validator("lat", "lon", "surface_z_m")(_finite)


class PlannerSpec(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    name: str = "astar"


class Scenario(_Strict):
    name: str
    description: str = ""
    world: WorldSpec
    start: Vec3 | None = None
    goal: Vec3 | None = None
    start_latlon: Vec3 | None = None  # lat (deg), lon (deg), depth (m, positive down)
    goal_latlon: Vec3 | None = None
    #: a goal region instead of a goal point (sphere, box, polygon; :mod:`ftastar.world.goal_region`)
    goal_region: GoalRegionSpec | None = None
    #: heading at the start / required heading at the goal, degrees from +x counter-clockwise
    #: (null: free); honoured by the kinodynamic planners (hybrid-ft-astar, ompl-kino:*)
    start_heading_deg: float | None = None
    goal_heading_deg: float | None = None
    vehicle: VehicleSpec = Field(default_factory=VehicleSpec)
    planner: PlannerSpec = Field(default_factory=PlannerSpec)
    #: ocean currents (one spec or a list, summed; :mod:`ftastar.currents.spec`); null: still water
    currents: CurrentsValue | None = None
    #: ISO 8601 UTC departure time (sets a tide's phase, picks the slice of time-varying data)
    departure_time: str | None = None
    #: geographic position of the local origin (ftastar.world.frames); null: none (or the terrain's)
    datum: DatumSpec | None = None
    #: the real world (obstacles, seabed, currents) when it differs from ``world:`` (the prior); null: the prior is right
    truth: TruthSpec | None = None
    source_path: str | None = Field(default=None, exclude=True)
    _c = field_validator("start", "goal", "start_latlon", "goal_latlon")(_finite)
    _t = field_validator("departure_time")(check_departure_time)

    @field_validator("start_heading_deg", "goal_heading_deg")
    @classmethod
    def _heading(cls, v):
        if v is not None and not math.isfinite(v):
            raise ValueError(f"must be a finite angle in degrees (got {v!r})")
        return v

    @model_validator(mode="after")
    def _endpoints(self):
        if self.goal_region is not None:
            both = [k for k in ("goal", "goal_latlon") if getattr(self, k) is not None]
            if both:
                raise ValueError(f"give either '{both[0]}' (a point) or 'goal_region', not both")
        for which in ("start", "goal") if self.goal_region is None else ("start",):
            if getattr(self, which) is None and getattr(self, which + "_latlon") is None:
                raise ValueError(f"'{which}' ([x, y, z] metres) is required")
        return self

    @model_validator(mode="after")
    def _truth_grid(self):
        if self.truth is not None:
            check_truth_grid(self.world, self.truth)
        return self

    @model_serializer(mode="wrap")
    def _drop_still_water(self, handler):
        """Unset ``currents``/``departure_time``/``truth`` are left out of dumps: older files and hashes stay the same."""
        d = handler(self)
        if isinstance(d, dict):
            for k in ("currents", "departure_time", "datum", "truth", "goal_region"):
                if d.get(k) is None:
                    d.pop(k, None)
        return d

    def content_hash(self) -> str:
        """Stable hash of the scenario content (for result stores)."""
        d = self.model_dump(mode="json")
        for k in ("start_heading_deg", "goal_heading_deg"):  # unset headings keep the older hashes
            if d.get(k) is None:
                d.pop(k, None)
        blob = json.dumps(d, sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


# ------------------------------------------------------------------ loading
def _loc(loc: tuple) -> str:
    out = ""
    currents = bool(loc) and (loc[0] == "currents" or tuple(loc[:2]) == ("truth", "currents"))
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("sphere", "box", "cylinder", "ellipsoid", "float", "tuple[float, float, float]", *GEO_TYPES):
            continue  # discriminator / union branch names are noise
        elif currents and part in BRANCH_NAMES:
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def _format_validation(err: ValidationError) -> InputError:
    e = err.errors()[0]
    raised = (e.get("ctx") or {}).get("error")
    if isinstance(raised, InputError):  # a validator that names its own field (truth.size)
        return raised
    field = _loc(e["loc"])
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "extra_forbidden":
        msg = "unknown key"
    elif e["type"] == "union_tag_invalid" and field.startswith(("currents", "truth.currents")):
        msg = f"unknown current type {e.get('input', {}).get('type')!r}; allowed: {', '.join(CURRENT_TYPES)}"
    elif e["type"] == "union_tag_not_found" and field.startswith(("currents", "truth.currents")):
        msg = f"missing 'type' ({', '.join(CURRENT_TYPES)})"
    elif e["type"] == "union_tag_invalid":
        msg = (f"unknown obstacle type {e.get('input', {}).get('type')!r}; allowed: sphere, box, cylinder, ellipsoid, "
               + ", ".join(GEO_TYPES))
    elif e["type"] == "union_tag_not_found":
        msg = "missing 'type' (sphere, box, cylinder, ellipsoid, " + ", ".join(GEO_TYPES) + ")"
    elif e["type"] == "missing":
        msg = "required key is missing"
    if "input" in e and e["type"] not in ("extra_forbidden", "missing", "union_tag_invalid") and not isinstance(e["input"], dict):
        msg += f" (got {clip_message(repr(e['input']), 120)})"
    # a 200k-element list must not become a 600 KB "one line" message
    return InputError(clip_message(field or "scenario", 200), clip_message(msg))


def scenario_from_dict(data: Any, source: str | None = None) -> Scenario:
    """Validate a scenario given as a dict (the YAML form) into a :class:`Scenario`.

    Parameters
    ----------
    data : dict
        ``name``, ``world`` (size or voxel map or terrain, resolution, obstacles), ``start``
        and ``goal`` (metres, or ``start_latlon``/``goal_latlon``), ``vehicle``, ``planner``.
    source : str, optional
        Where it came from (a file path), for messages and relative data paths.

    Raises
    ------
    InputError
        Naming the first offending field (``world.obstacles[2].radius``) and what is allowed.
    """
    if not isinstance(data, dict):
        raise InputError(source or "scenario", "a scenario must be a YAML mapping")
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as err:
        raise _format_validation(err) from None
    if source:
        sc = sc.model_copy(update={"source_path": source})
    return sc


def bundled_dir() -> Path:
    return Path(str(resources.files("ftastar.world") / "scenarios"))


def bundled_names() -> list[str]:
    return sorted(p.stem for p in bundled_dir().glob("*.yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a scenario from a YAML file path or a bundled name (e.g. ``paper-6``)."""
    p = Path(name_or_path)
    if not p.is_file():
        cand = bundled_dir() / f"{name_or_path}.yaml"
        if cand.is_file():
            p = cand
        else:
            raise InputError(
                "scenario",
                f"{str(name_or_path)!r} is neither a file nor a bundled scenario; bundled: {', '.join(bundled_names())}",
            )
    data = load_yaml_file(p, str(p))  # UTF-8 only, no duplicate keys, bounded size and depth
    return scenario_from_dict(data, str(p))
