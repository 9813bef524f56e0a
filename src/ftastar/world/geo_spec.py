"""The scenario schema of geographic obstacles and no-go zones: polygon prisms, circles, point hazards.

These entries go in a scenario's ``world.obstacles`` list next to the metric
primitives (docs/missions.md):

- ``{type: polygon, latlon: [[lat, lon], ...], depth: [d_min, d_max]}`` -- a vertical
  prism over a depth band (metres below the sea surface; omitted: the whole water
  column).  ``xy: [[x, y], ...]`` gives the polygon in local metres instead, and
  ``geojson: FILE`` reads it from an RFC 7946 file (lon, lat order; Polygon or
  MultiPolygon geometries, holes honoured; ``where: {property: value}`` keeps only the
  features whose properties match).  ``z: [z_min, z_max]`` (local elevation) replaces
  ``depth`` when the world has no sea surface of its own.
- ``{type: circle, centre_latlon: [lat, lon], radius: m, depth: [..]}`` -- a vertical
  cylinder.
- ``{type: hazard, latlon: [lat, lon, depth], radius: m}`` -- a sphere.

Validation here needs no frame: inline polygons are checked for validity
(self-intersection) with shapely in their own coordinates; the conversion to the
world's local frame happens when the world is built (:mod:`ftastar.world.geo_obstacles`).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

#: the obstacle ``type`` values this module adds
GEO_TYPES = ("polygon", "circle", "hazard")

LatLon = tuple[float, float]
Band = tuple[float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _check_finite(values) -> None:
    for x in values:
        if not math.isfinite(float(x)):
            raise ValueError(f"must be finite (got {x})")


def _check_lat_lon(lat: float, lon: float) -> None:
    if not (-90.0 <= lat <= 90.0):
        raise ValueError(f"latitude must be in [-90, 90] degrees (got {lat:g}); points are [lat, lon]")
    if not (-180.0 <= lon <= 360.0):
        raise ValueError(f"longitude must be in [-180, 360] degrees (got {lon:g})")


def _check_band(v: Band | None, what: str) -> Band | None:
    if v is None:
        return v
    _check_finite(v)
    if v[1] <= v[0]:
        raise ValueError(f"{what} must be [low, high] with high > low (got {list(v)})")
    return v


def polygon_problem(ring_xy: list[tuple[float, float]]) -> str | None:
    """Why a ring of vertices (any planar coordinates) is not a valid simple polygon, or None.

    Uses shapely's ``is_valid`` / ``explain_validity`` (self-intersections, repeated
    rings, zero area).
    """
    import shapely

    poly = shapely.Polygon(ring_xy)
    if not poly.is_valid:
        why = shapely.is_valid_reason(poly)
        if why.startswith("Self-intersection"):
            return f"self-intersects ({why}); list the vertices in order around the boundary"
        return f"is not a valid polygon: {why}"
    if poly.area <= 0.0:
        return "has zero area (all vertices on one line?)"
    return None


def _check_ring(v, planar):
    if len(planar) < 3:
        raise ValueError(f"a polygon needs at least 3 vertices (got {len(planar)})")
    why = polygon_problem(planar)
    if why is not None:
        raise ValueError(f"the polygon {why}")
    return v


class PolygonSpec(_Strict):
    """A vertical prism over a polygon (inline lat/lon, local x/y, or a GeoJSON file)."""

    type: Literal["polygon"]
    latlon: list[LatLon] | None = None
    xy: list[tuple[float, float]] | None = None
    geojson: str | None = None
    where: dict[str, str | int | float | bool] | None = None
    depth: Band | None = None
    z: Band | None = None
    name: str | None = None

    @field_validator("latlon")
    @classmethod
    def _latlon(cls, v):
        if v is None:
            return v
        for lat, lon in v:
            _check_finite((lat, lon))
            _check_lat_lon(lat, lon)
        return _check_ring(v, [(b, a) for a, b in v])

    @field_validator("xy")
    @classmethod
    def _xy(cls, v):
        if v is not None:
            for p in v:
                _check_finite(p)
            _check_ring(v, list(v))
        return v

    @field_validator("depth")
    @classmethod
    def _depth(cls, v):
        v = _check_band(v, "depth")
        if v is not None and v[0] < 0:
            raise ValueError(f"depths are metres below the sea surface, >= 0 (got {list(v)})")
        return v

    @field_validator("z")
    @classmethod
    def _z(cls, v):
        return _check_band(v, "z")

    @model_validator(mode="after")
    def _one_source(self):
        given = [k for k in ("latlon", "xy", "geojson") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'latlon' ([[lat, lon], ...]), 'xy' ([[x, y], ...] metres) or "
                             f"'geojson' (a file); got {', '.join(given) or 'none'}")
        if self.depth is not None and self.z is not None:
            raise ValueError("give 'depth' (metres below the surface) or 'z' (local elevation), not both")
        if self.where is not None and self.geojson is None:
            raise ValueError("'where' filters GeoJSON features; it needs 'geojson'")
        return self


class CircleSpec(_Strict):
    """A vertical cylinder around a lat/lon centre (``radius`` metres) over a depth band."""

    type: Literal["circle"]
    centre_latlon: LatLon
    radius: float = Field(gt=0)
    depth: Band | None = None
    z: Band | None = None
    name: str | None = None

    @field_validator("centre_latlon")
    @classmethod
    def _c(cls, v):
        _check_finite(v)
        _check_lat_lon(*v)
        return v

    @field_validator("radius")
    @classmethod
    def _r(cls, v):
        _check_finite((v,))
        return v

    @field_validator("depth")
    @classmethod
    def _depth(cls, v):
        v = _check_band(v, "depth")
        if v is not None and v[0] < 0:
            raise ValueError(f"depths are metres below the sea surface, >= 0 (got {list(v)})")
        return v

    @field_validator("z")
    @classmethod
    def _z(cls, v):
        return _check_band(v, "z")

    @model_validator(mode="after")
    def _one_band(self):
        if self.depth is not None and self.z is not None:
            raise ValueError("give 'depth' (metres below the surface) or 'z' (local elevation), not both")
        return self


class HazardSpec(_Strict):
    """A point hazard: a sphere of ``radius`` metres around ``[lat, lon, depth]``."""

    type: Literal["hazard"]
    latlon: tuple[float, float, float]
    radius: float = Field(gt=0)
    name: str | None = None

    @field_validator("latlon")
    @classmethod
    def _p(cls, v):
        _check_finite(v)
        _check_lat_lon(v[0], v[1])
        return v

    @field_validator("radius")
    @classmethod
    def _r(cls, v):
        _check_finite((v,))
        return v
