"""The mission file: YAML validated with pydantic (strict), legs in order.

A mission names a scenario (a file, a bundled name, or an inline ``world``), the
vehicle and planner, a start pose and ordered ``legs`` (docs/missions.md):
``goto``, ``survey`` (a lawnmower over a polygon), ``loiter``, ``surface``.
Points are ``point: [x, y, z]`` (local metres, z up) or ``latlon: [lat, lon, depth]``
(degrees, degrees, metres below the sea surface).  Headings in a mission file are
compass bearings (degrees clockwise from north), as on a chart.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import InputError
from ..formatting import clip_message
from ..world.geo_spec import CircleSpec, HazardSpec, PolygonSpec, polygon_problem
from ..world.goal_region import GoalRegionSpec
from ..yaml_io import load_yaml_file

Vec3 = tuple[float, float, float]
#: the leg ``type`` values
LEG_TYPES = ("goto", "survey", "loiter", "surface")
#: survey turn styles
TURN_STYLES = ("dubins", "bulb", "skip")
DEFAULT_PLANNER = "improved-ft-astar"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _finite(values) -> None:
    for x in values if isinstance(values, (list, tuple)) else (values,):
        if x is not None and not math.isfinite(float(x)):
            raise ValueError(f"must be finite (got {x})")


class _Point(_Strict):
    """A point as ``point: [x, y, z]`` (metres) or ``latlon: [lat, lon, depth]``."""

    point: Vec3 | None = None
    latlon: Vec3 | None = None

    @field_validator("point", "latlon")
    @classmethod
    def _pt(cls, v):
        if v is not None:
            _finite(v)
        return v

    @field_validator("latlon")
    @classmethod
    def _ll(cls, v):
        if v is not None and not (-90 <= v[0] <= 90 and -180 <= v[1] <= 360):
            raise ValueError(f"must be [lat, lon, depth] with lat in [-90, 90] and lon in [-180, 360] (got {list(v)})")
        return v

    def has_point(self) -> bool:
        """True when ``point`` or ``latlon`` is given."""
        return self.point is not None or self.latlon is not None

    def _one(self, required: bool) -> None:
        if self.point is not None and self.latlon is not None:
            raise ValueError("give 'point' ([x, y, z] metres) or 'latlon' ([lat, lon, depth]), not both")
        if required and not self.has_point():
            raise ValueError("give 'point' ([x, y, z] metres) or 'latlon' ([lat, lon, depth])")


class _Speed(_Strict):
    speed_m_s: float | None = Field(default=None, gt=0)
    name: str | None = None

    @field_validator("speed_m_s")
    @classmethod
    def _s(cls, v):
        _finite(v)
        return v


class StartSpec(_Point):
    """The start pose: a point and an optional compass bearing (degrees; null: free)."""

    bearing_deg: float | None = None

    @field_validator("bearing_deg")
    @classmethod
    def _b(cls, v):
        _finite(v)
        return v

    @model_validator(mode="after")
    def _check(self):
        self._one(True)
        return self


class GotoLeg(_Point, _Speed):
    """Go to a point, or into a goal region (planned transit; the planner ends on the region's cheapest voxel)."""

    type: Literal["goto"]
    #: a goal region instead of a point (the scenario's ``goal_region:`` forms, docs/goal-regions.md)
    region: GoalRegionSpec | None = None

    @model_validator(mode="after")
    def _check(self):
        if self.region is not None and self.has_point():
            raise ValueError("give a point ('point' or 'latlon') or a 'region', not both")
        self._one(self.region is None)
        return self


class SurveyLeg(_Speed):
    """A lawnmower over a polygon at a depth or an altitude above the seabed."""

    type: Literal["survey"]
    polygon_latlon: list[tuple[float, float]] | None = None
    polygon_xy: list[tuple[float, float]] | None = None
    depth_m: float | None = Field(default=None, ge=0)
    altitude_m: float | None = Field(default=None, gt=0)
    line_spacing_m: float = Field(gt=0)
    #: compass bearing of the lines (degrees), or ``auto``: the direction that needs the fewest lines
    line_heading_deg: float | Literal["auto"] = "auto"
    turn: Literal["dubins", "bulb", "skip"] = "dubins"
    #: a line crossing an obstacle: ``detour`` (plan around the blocked part) or ``skip`` (drop the line)
    blocked: Literal["detour", "skip"] = "detour"

    @field_validator("depth_m", "altitude_m", "line_spacing_m")
    @classmethod
    def _f(cls, v):
        _finite(v)
        return v

    @field_validator("line_heading_deg")
    @classmethod
    def _h(cls, v):
        if v != "auto":
            _finite(v)
        return v

    @field_validator("polygon_latlon", "polygon_xy")
    @classmethod
    def _poly(cls, v, info):
        if v is None:
            return v
        for p in v:
            _finite(p)
        if len(v) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices (got {len(v)})")
        pts = [(b, a) for a, b in v] if info.field_name == "polygon_latlon" else list(v)
        why = polygon_problem(pts)
        if why is not None:
            raise ValueError(f"the survey polygon {why}")
        return v

    @model_validator(mode="after")
    def _check(self):
        polys = [k for k in ("polygon_latlon", "polygon_xy") if getattr(self, k) is not None]
        if len(polys) != 1:
            raise ValueError("give exactly one of 'polygon_latlon' ([[lat, lon], ...]) or 'polygon_xy' ([[x, y], ...] m)")
        if (self.depth_m is None) == (self.altitude_m is None):
            raise ValueError("give exactly one of 'depth_m' (below the surface) or 'altitude_m' (above the seabed)")
        return self


class LoiterLeg(_Point, _Speed):
    """Stay ``duration_s`` at a point (default: where the previous leg ended): circling, or holding."""

    type: Literal["loiter"]
    duration_s: float = Field(gt=0)
    mode: Literal["circle", "hold"] = "circle"

    @field_validator("duration_s")
    @classmethod
    def _d(cls, v):
        _finite(v)
        return v

    @model_validator(mode="after")
    def _check(self):
        self._one(False)
        return self


class SurfaceLeg(_Speed):
    """Climb to the surface (the shallowest free depth) from where the previous leg ended."""

    type: Literal["surface"]


LegSpec = Annotated[GotoLeg | SurveyLeg | LoiterLeg | SurfaceLeg, Field(discriminator="type")]
NoGoSpec = Annotated[PolygonSpec | CircleSpec | HazardSpec, Field(discriminator="type")]


class MissionSpec(_Strict):
    """A whole mission file."""

    name: str = "mission"
    description: str = ""
    #: a scenario file (relative to the mission file) or a bundled name; or give ``world`` (and ``datum``) inline
    scenario: str | None = None
    world: dict[str, Any] | None = None
    datum: dict[str, Any] | None = None
    #: the scenario's vehicle section replaced (``model`` and overrides); null: the scenario's
    vehicle: dict[str, Any] | None = None
    #: planner name, or a mapping ``{name: ..., <params>}``
    planner: str | dict[str, Any] = DEFAULT_PLANNER
    start: StartSpec
    legs: list[LegSpec] = Field(min_length=1)
    #: replace a planned transit's head (and tail, into a survey line) by Dubins joins tangent to the
    #: vehicle's heading where they are free (mission.joins); false: the planner's path as it is
    heading_joins: bool = True
    #: geographic no-go zones added to the world's obstacles (polygon, circle, hazard)
    no_go: list[NoGoSpec] = Field(default_factory=list)
    source_path: str | None = Field(default=None, exclude=True)

    @model_validator(mode="after")
    def _one_world(self):
        if (self.scenario is None) == (self.world is None):
            raise ValueError("give exactly one of 'scenario' (a file or bundled name) or 'world' (inline)")
        if self.datum is not None and self.world is None:
            raise ValueError("'datum' goes with an inline 'world'; a scenario file has its own")
        return self


_BRANCHES = (*LEG_TYPES, "polygon", "circle", "hazard", "float", "literal['auto']")


def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _BRANCHES or str(part).startswith("tuple["):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def mission_from_dict(data: Any, source: str | None = None) -> MissionSpec:
    """Validate a mission given as a dict (the YAML form).

    Raises
    ------
    InputError
        Naming the first offending field (``legs[2].line_spacing_m``) and what is allowed.
    """
    if not isinstance(data, dict):
        raise InputError(source or "mission", "a mission must be a YAML mapping")
    try:
        m = MissionSpec.model_validate(data)
    except ValidationError as err:
        e = err.errors()[0]
        fld = _loc(e["loc"]) or "mission"
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "union_tag_invalid" and fld.startswith("legs"):
            msg = f"unknown leg type {e.get('input', {}).get('type')!r}; allowed: {', '.join(LEG_TYPES)}"
        elif e["type"] == "union_tag_not_found" and fld.startswith("legs"):
            msg = f"missing 'type' ({', '.join(LEG_TYPES)})"
        elif e["type"] == "union_tag_invalid":
            msg = f"unknown no-go type {e.get('input', {}).get('type')!r}; allowed: polygon, circle, hazard"
        elif e["type"] == "missing":
            msg = "required key is missing"
        elif "input" in e and not isinstance(e["input"], dict):
            msg += f" (got {clip_message(repr(e['input']), 120)})"
        raise InputError(clip_message(fld, 200), clip_message(msg)) from None
    if source:
        m = m.model_copy(update={"source_path": source})
    return m


def load_mission(path: str | Path) -> MissionSpec:
    """Read and validate a mission YAML file."""
    p = Path(path)
    if not p.is_file():
        raise InputError("mission", f"no such mission file {str(path)!r}")
    return mission_from_dict(load_yaml_file(p, str(p)), str(p))
