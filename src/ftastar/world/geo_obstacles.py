"""Geographic obstacles and no-go zones in the local frame: polygon prisms, circles, point hazards.

The scenario entries (:mod:`ftastar.world.geo_spec`) are given in lat/lon (or local
x/y) and a depth band; when the world is built they are converted once into the
world's local frame (:func:`ftastar.world.frames.frame_of`: the terrain's projection
or the scenario's ``datum``) and become obstacles of the project's
:class:`~ftastar.world.obstacles.Obstacle` protocol:

- :class:`PolygonPrism` -- a vertical prism over a polygon with holes (or several
  polygons).  Its signed distance is exact: the planar signed distance to the polygon
  (distance to the nearest edge, negative inside by the even-odd rule, compiled)
  combined with the vertical band as a cylinder combines radius and height.
- :class:`CircleZone` -- a vertical cylinder (planar distance ``|p - c| - r``).
- :class:`Hazard` -- a sphere.

Polygon edges are straight in the local frame (a few centimetres from the
great-circle edge over a kilometre).  The whole water column (no ``depth``) spans
the world's height plus one voxel each way.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from numba import njit

from ..errors import InputError
from ..formatting import clip_message, fmt_point
from .geo_spec import GEO_TYPES, CircleSpec, HazardSpec, PolygonSpec

Mesh = tuple[np.ndarray, np.ndarray]

#: Vertices of a circle zone's plotted ring.
CIRCLE_SEGMENTS = 48
#: Largest GeoJSON file read (bytes).
MAX_GEOJSON_BYTES = 64 * 1024 * 1024
#: Finite stand-in for an unbounded band (metres), so boxes and meshes stay finite.
UNBOUNDED_M = 1.0e7

__all__ = ["GEO_TYPES", "CircleZone", "GeoContext", "Hazard", "PolygonPrism", "geo_obstacle_from_spec",
           "polygon_signed_distance", "read_geojson_polygons", "sphere_mesh"]


@njit(cache=True)
def _polygon_sd2(px, py, ax, ay, bx, by):
    """Signed planar distance from points to the union of closed rings (edges a -> b); even-odd inside."""
    n = px.shape[0]
    m = ax.shape[0]
    out = np.empty(n)
    for i in range(n):
        x = px[i]
        y = py[i]
        best = np.inf
        inside = False
        for k in range(m):
            ex = bx[k] - ax[k]
            ey = by[k] - ay[k]
            wx = x - ax[k]
            wy = y - ay[k]
            ll = ex * ex + ey * ey
            t = (wx * ex + wy * ey) / ll if ll > 0.0 else 0.0
            t = min(max(t, 0.0), 1.0)
            dx = wx - t * ex
            dy = wy - t * ey
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
            if (ay[k] > y) != (by[k] > y) and x < ax[k] + (y - ay[k]) * ex / ey:
                inside = not inside
        d = np.sqrt(best)
        out[i] = -d if inside else d
    return out


def _edges(rings: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    A = np.concatenate([r for r in rings])
    B = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    return (np.ascontiguousarray(A[:, 0]), np.ascontiguousarray(A[:, 1]), np.ascontiguousarray(B[:, 0]),
            np.ascontiguousarray(B[:, 1]))


def polygon_signed_distance(rings, x, y) -> np.ndarray:
    """Signed planar distance (m, negative inside) from points to a polygon given by its rings.

    Parameters
    ----------
    rings : sequence of (K, 2) arrays
        Every ring (exteriors and holes of one or several polygons), metres, not closed
        (the last vertex connects to the first).  Inside is decided by the even-odd rule.
    x, y : array_like
        Broadcastable coordinates, metres.

    Returns
    -------
    ndarray
        The broadcast shape of ``x`` and ``y``.
    """
    rings = tuple(np.asarray(r, dtype=np.float64).reshape(-1, 2) for r in rings)
    X, Y = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(y, np.float64))
    ax, ay, bx, by = _edges(rings)
    out = _polygon_sd2(np.ascontiguousarray(X).ravel(), np.ascontiguousarray(Y).ravel(), ax, ay, bx, by)
    return out.reshape(X.shape)


def _band_distance(d2, z, z_min: float, z_max: float):
    """Combine a planar signed distance with a vertical band (exact, as a cylinder's)."""
    dz = np.maximum(z_min - z, z - z_max)
    outside = np.sqrt(np.maximum(d2, 0.0) ** 2 + np.maximum(dz, 0.0) ** 2)
    return outside + np.minimum(np.maximum(d2, dz), 0.0)


def _prism_mesh(rings: tuple[np.ndarray, ...], polygon: Any, z_min: float, z_max: float) -> Mesh:
    """Side walls of every ring plus top and bottom caps (constrained Delaunay of the polygon)."""
    import shapely

    z0, z1 = max(z_min, -UNBOUNDED_M), min(z_max, UNBOUNDED_M)
    verts, tris = [], []
    base = 0
    for r in rings:
        n = len(r)
        bottom = np.column_stack([r, np.full(n, z0)])
        top = np.column_stack([r, np.full(n, z1)])
        i = np.arange(n)
        j = (i + 1) % n
        verts += [bottom, top]
        tris += [np.column_stack([base + i, base + j, base + n + i]), np.column_stack([base + j, base + n + j, base + n + i])]
        base += 2 * n
    cap = shapely.constrained_delaunay_triangles(polygon)
    for tri in getattr(cap, "geoms", []):
        c = np.asarray(tri.exterior.coords)[:3]
        for zc in (z0, z1):
            verts.append(np.column_stack([c, np.full(3, zc)]))
            tris.append(np.array([[base, base + 1, base + 2]]))
            base += 3
    return np.vstack(verts), np.vstack(tris).astype(np.int64)


def _band_text(z_min: float, z_max: float, surface_z: float | None) -> str:
    if surface_z is not None:
        return f"depth {surface_z - z_max:g} .. {surface_z - z_min:g} m"
    return f"z {z_min:g} .. {z_max:g} m"


@dataclass(frozen=True, eq=False)
class PolygonPrism:
    """A vertical prism over a polygon (local metres): every ring, and the band ``z_min``..``z_max``."""

    rings: tuple[np.ndarray, ...]
    z_min: float
    z_max: float
    spec: dict[str, Any] = field(default_factory=dict)
    surface_z_m: float | None = None
    kind: str = "polygon"

    def __post_init__(self):
        object.__setattr__(self, "rings", tuple(np.asarray(r, np.float64).reshape(-1, 2) for r in self.rings))
        object.__setattr__(self, "_edges", _edges(self.rings))

    @property
    def polygon(self) -> Any:
        """The planar footprint as a shapely (Multi)Polygon in local metres (holes by the even-odd rule)."""
        import shapely

        geom = shapely.Polygon()
        for r in self.rings:
            geom = shapely.symmetric_difference(geom, shapely.Polygon(r))
        return geom

    @property
    def centre(self) -> np.ndarray:
        lo, hi = self.aabb()
        return 0.5 * (lo + hi)

    def signed_distance(self, x, y, z):
        X, Y, Z = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(y, np.float64), np.asarray(z, np.float64))
        ax, ay, bx, by = self._edges
        d2 = _polygon_sd2(np.ascontiguousarray(X).ravel(), np.ascontiguousarray(Y).ravel(), ax, ay, bx, by)
        return _band_distance(d2.reshape(X.shape), Z, self.z_min, self.z_max)

    def aabb(self):
        P = np.vstack(self.rings)
        lo = np.array([P[:, 0].min(), P[:, 1].min(), max(self.z_min, -UNBOUNDED_M)])
        hi = np.array([P[:, 0].max(), P[:, 1].max(), min(self.z_max, UNBOUNDED_M)])
        return lo, hi

    def to_spec(self) -> dict[str, Any]:
        """The scenario entry this prism was built from (lat/lon, x/y or GeoJSON form)."""
        return dict(self.spec) if self.spec else {"type": "polygon", "xy": np.vstack(self.rings[:1]).tolist(),
                                                  "z": [self.z_min, self.z_max]}

    def mesh(self, segments: int | None = None) -> Mesh:
        """Walls of every ring and triangulated caps (``segments`` is ignored)."""
        return _prism_mesh(self.rings, self.polygon, self.z_min, self.z_max)

    def describe(self) -> str:
        """One line: name, vertex count, area and the band."""
        name = self.spec.get("name") or self.spec.get("geojson") or "polygon"
        n = sum(len(r) for r in self.rings)
        return (f"polygon {name!s} ({len(self.rings)} ring(s), {n} vertices, {self.polygon.area:.0f} m^2), "
                f"{_band_text(self.z_min, self.z_max, self.surface_z_m)}")

    def volume_m3(self) -> float:
        """Footprint area times band height, cubic metres (the band clipped to :data:`UNBOUNDED_M`)."""
        lo, hi = self.aabb()
        return float(self.polygon.area) * float(hi[2] - lo[2])


@dataclass(frozen=True, eq=False)
class CircleZone:
    """A vertical cylinder ``radius`` metres around ``center`` (local x, y) over ``z_min``..``z_max``."""

    center: tuple[float, float]
    radius: float
    z_min: float
    z_max: float
    spec: dict[str, Any] = field(default_factory=dict)
    surface_z_m: float | None = None
    kind: str = "circle"

    @property
    def centre(self) -> np.ndarray:
        lo, hi = self.aabb()
        return 0.5 * (lo + hi)

    def signed_distance(self, x, y, z):
        d2 = np.sqrt((np.asarray(x, float) - self.center[0]) ** 2 + (np.asarray(y, float) - self.center[1]) ** 2) - self.radius
        return _band_distance(d2, np.asarray(z, float), self.z_min, self.z_max)

    def aabb(self):
        lo = np.array([self.center[0] - self.radius, self.center[1] - self.radius, max(self.z_min, -UNBOUNDED_M)])
        hi = np.array([self.center[0] + self.radius, self.center[1] + self.radius, min(self.z_max, UNBOUNDED_M)])
        return lo, hi

    def to_spec(self) -> dict[str, Any]:
        """The scenario entry this circle was built from."""
        return dict(self.spec)

    def _ring(self, n: int = CIRCLE_SEGMENTS) -> np.ndarray:
        t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        return np.column_stack([self.center[0] + self.radius * np.cos(t), self.center[1] + self.radius * np.sin(t)])

    def mesh(self, segments: int | None = None) -> Mesh:
        """Side and caps of the cylinder (``segments`` around, default :data:`CIRCLE_SEGMENTS`)."""
        import shapely

        ring = self._ring(CIRCLE_SEGMENTS if segments is None else int(segments))
        return _prism_mesh((ring,), shapely.Polygon(ring), self.z_min, self.z_max)

    def describe(self) -> str:
        """One line: centre, radius and band."""
        return (f"circle {self.spec.get('name') or ''} centre {fmt_point(self.center)} m, radius {self.radius:g} m, "
                f"{_band_text(self.z_min, self.z_max, self.surface_z_m)}").replace("circle  ", "circle ")

    def volume_m3(self) -> float:
        """Cubic metres (the band clipped to :data:`UNBOUNDED_M`)."""
        lo, hi = self.aabb()
        return math.pi * self.radius ** 2 * float(hi[2] - lo[2])


def sphere_mesh(centre, radius: float, segments: tuple[int, int] = (36, 18)) -> Mesh:
    """Latitude-longitude mesh of a sphere: vertices (V, 3), triangles (T, 3)."""
    nu, nv = segments
    U, V = np.meshgrid(np.linspace(0.0, 2 * np.pi, nu + 1), np.linspace(0.0, np.pi, nv + 1), indexing="ij")
    c = np.asarray(centre, float)
    P = np.stack([c[0] + radius * np.cos(U) * np.sin(V), c[1] + radius * np.sin(U) * np.sin(V),
                  c[2] + radius * np.cos(V)], axis=-1).reshape(-1, 3)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b, cc, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    T = np.concatenate([np.stack([a, b, cc], -1).reshape(-1, 3), np.stack([a, cc, d], -1).reshape(-1, 3)])
    return P, T


@dataclass(frozen=True, eq=False)
class Hazard:
    """A point hazard: a sphere around a local point, keeping its geographic scenario entry."""

    center: tuple[float, float, float]
    radius: float
    spec: dict[str, Any] = field(default_factory=dict)
    kind: str = "hazard"

    @property
    def centre(self) -> np.ndarray:
        return np.asarray(self.center, dtype=np.float64)

    def signed_distance(self, x, y, z):
        c = self.center
        return np.sqrt((np.asarray(x, float) - c[0]) ** 2 + (np.asarray(y, float) - c[1]) ** 2
                       + (np.asarray(z, float) - c[2]) ** 2) - self.radius

    def aabb(self):
        return self.centre - self.radius, self.centre + self.radius

    def to_spec(self) -> dict[str, Any]:
        """The scenario entry this hazard was built from."""
        return dict(self.spec)

    def mesh(self, segments: int | None = None) -> Mesh:
        """Latitude-longitude mesh (``segments`` around; default 36 x 18)."""
        seg = (36, 18) if segments is None else (int(segments), max(int(segments) // 2, 2))
        return sphere_mesh(self.center, self.radius, seg)

    def describe(self) -> str:
        """One line: where and how large."""
        ll = self.spec.get("latlon")
        where = f" (lat {ll[0]:g}, lon {ll[1]:g}, depth {ll[2]:g} m)" if ll else ""
        return f"hazard centre {fmt_point(self.center)} m{where}, radius {self.radius:g} m"

    def volume_m3(self) -> float:
        """Cubic metres."""
        return 4.0 / 3.0 * math.pi * self.radius ** 3


# ------------------------------------------------------------------ building
@dataclass
class GeoContext:
    """What converting geographic entries needs: the frame, the grid, the data directory.

    ``frame`` is a :class:`ftastar.world.frames.LocalFrame` (None: the world has no
    geographic reference -- only ``xy`` polygons with ``z`` bands then work);
    ``surface_z_m`` is the sea surface's local z (depth = surface - z).
    """

    frame: Any = None
    grid: Any = None
    base_dir: str | None = None
    surface_z_m: float = 0.0

    @classmethod
    def of(cls, grid: Any = None, terrain: Any = None, base_dir: str | None = None, scenario: Any = None) -> GeoContext:
        """The context of a world being built (its grid and terrain) and its scenario (``datum``)."""
        from .frames import frame_of

        frame = frame_of(SimpleNamespace(terrain=terrain, grid=grid), scenario)
        if frame is not None:
            surface = float(frame.surface_z_m)
        elif terrain is not None or grid is None:
            surface = 0.0
        else:
            surface = float(grid.upper_m[2])
        return cls(frame, grid, base_dir, surface)

    def need_frame(self, fld: str) -> Any:
        """The frame, or InputError naming ``fld`` when the world has no geographic reference."""
        if self.frame is None:
            from .frames import NO_FRAME_HINT

            raise InputError(fld, f"lat/lon needs a geographic frame: {NO_FRAME_HINT}")
        return self.frame

    def local_xy(self, lat, lon, fld: str) -> np.ndarray:
        """Lat/lon degrees -> local (N, 2) metres."""
        P = self.need_frame(fld).from_latlon(np.atleast_1d(lat), np.atleast_1d(lon), 0.0)
        return np.atleast_2d(P)[:, :2]

    def band(self, spec: Any) -> tuple[float, float]:
        """The local z band of a ``depth``/``z`` entry; the whole water column when neither is given."""
        if getattr(spec, "z", None) is not None:
            return float(spec.z[0]), float(spec.z[1])
        if getattr(spec, "depth", None) is not None:
            return self.surface_z_m - float(spec.depth[1]), self.surface_z_m - float(spec.depth[0])
        if self.grid is None:
            return -math.inf, math.inf
        pad = float(np.max(self.grid.resolution))
        top = max(float(self.grid.upper_m[2]), self.surface_z_m)
        return float(self.grid.origin[2]) - pad, top + pad


def read_geojson_polygons(path: str | Path, where: dict | None = None, fld: str = "geojson") -> list[Any]:
    """The Polygon/MultiPolygon features of a GeoJSON file as shapely polygons in (lon, lat) degrees.

    Parameters
    ----------
    path : str or Path
        An RFC 7946 file: a FeatureCollection, a Feature or a bare geometry.
    where : dict, optional
        Keep only features whose ``properties`` equal every given value.
    fld : str
        The field named in errors.

    Raises
    ------
    InputError
        Missing or unreadable file, no polygon (after the filter), an invalid polygon.
    """
    import shapely
    from shapely.geometry import shape

    p = Path(path)
    if not p.is_file():
        raise InputError(fld, f"no such GeoJSON file {str(p)!r}")
    if p.stat().st_size > MAX_GEOJSON_BYTES:
        raise InputError(fld, f"{str(p)!r} is larger than {MAX_GEOJSON_BYTES // 2**20} MiB")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(fld, f"{str(p)!r} is not GeoJSON (UTF-8 JSON): {clip_message(str(err), 120)}") from None
    if not isinstance(doc, dict):
        raise InputError(fld, f"{str(p)!r} is not a GeoJSON object")
    if doc.get("type") == "FeatureCollection":
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise InputError(fld, f"{str(p)!r}: a FeatureCollection needs a 'features' list")
    elif doc.get("type") == "Feature":
        feats = [doc]
    else:
        feats = [{"type": "Feature", "properties": {}, "geometry": doc}]
    polys, found = [], []
    for i, f in enumerate(feats):
        if not isinstance(f, dict) or not isinstance(f.get("geometry"), dict):
            found.append("no geometry")
            continue
        props = f.get("properties") or {}
        if where and not all(isinstance(props, dict) and props.get(k) == v for k, v in where.items()):
            continue
        kind = f["geometry"].get("type")
        found.append(str(kind))
        if kind not in ("Polygon", "MultiPolygon"):
            continue
        try:
            geom = shape(f["geometry"])
        except (ValueError, TypeError, AttributeError, IndexError, KeyError) as err:
            raise InputError(fld, f"{str(p)!r} feature {i}: unreadable {kind}: {clip_message(str(err), 120)}") from None
        if geom.is_empty or not geom.is_valid:
            why = "is empty" if geom.is_empty else shapely.is_valid_reason(geom)
            raise InputError(fld, f"{str(p)!r} feature {i} is not a valid polygon: {why}")
        polys += list(getattr(geom, "geoms", [geom]))
    if not polys:
        what = ", ".join(sorted(set(found))) or "no features"
        filt = f" matching {where}" if where else ""
        raise InputError(fld, f"{str(p)!r} has no Polygon or MultiPolygon feature{filt} (found: {what})")
    for poly in polys:
        lon, lat = np.asarray(poly.exterior.coords).T
        if np.any(np.abs(lat) > 90.0) or np.any((lon < -180.0) | (lon > 360.0)):
            raise InputError(fld, f"{str(p)!r}: coordinates must be [lon, lat] degrees (RFC 7946); got a latitude "
                                  f"beyond 90 or a longitude beyond [-180, 360]")
    return polys


def _rings_of(poly: Any) -> list[np.ndarray]:
    rings = [np.asarray(poly.exterior.coords)[:-1]] + [np.asarray(h.coords)[:-1] for h in poly.interiors]
    return [r[:, :2] for r in rings]


def _spec_dict(spec: Any) -> dict[str, Any]:
    d = spec.model_dump(mode="json") if hasattr(spec, "model_dump") else dict(spec)
    return {k: v for k, v in d.items() if v is not None}


def _validated(spec: Any, fld: str) -> Any:
    if isinstance(spec, (PolygonSpec, CircleSpec, HazardSpec)):
        return spec
    from pydantic import ValidationError

    cls: Any = {"polygon": PolygonSpec, "circle": CircleSpec, "hazard": HazardSpec}[spec["type"]]
    try:
        return cls.model_validate(dict(spec))
    except ValidationError as err:
        e = err.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        raise InputError(f"{fld}.{where}" if where else fld, e["msg"].removeprefix("Value error, ")) from None


def geo_obstacle_from_spec(spec: Any, context: GeoContext | None = None, fld: str = "world.obstacles") -> Any:
    """The local-frame obstacle of one geographic scenario entry (``polygon``, ``circle``, ``hazard``).

    Parameters
    ----------
    spec : PolygonSpec, CircleSpec, HazardSpec or mapping
    context : GeoContext, optional
        The frame, grid and data directory (default: none -- only ``xy`` polygons with ``z``).
    fld : str
        The field named in errors (``world.obstacles[3]``).

    Returns
    -------
    PolygonPrism, CircleZone or Hazard
    """
    ctx = context or GeoContext()
    s = _validated(spec, fld)
    d = _spec_dict(s)
    if isinstance(s, HazardSpec):
        lat, lon, depth = s.latlon
        P = np.atleast_2d(ctx.need_frame(f"{fld}.latlon").from_latlon(lat, lon, depth))[0]
        return Hazard((float(P[0]), float(P[1]), float(P[2])), float(s.radius), d)
    z0, z1 = ctx.band(s)
    surface = ctx.surface_z_m if (ctx.frame is not None or s.depth is not None) else None
    if isinstance(s, CircleSpec):
        c = ctx.local_xy(s.centre_latlon[0], s.centre_latlon[1], f"{fld}.centre_latlon")[0]
        return CircleZone((float(c[0]), float(c[1])), float(s.radius), z0, z1, d, surface)
    rings: list[np.ndarray] = []
    if s.xy is not None:
        rings = [np.asarray(s.xy, np.float64)]
    elif s.latlon is not None:
        ll = np.asarray(s.latlon, np.float64)
        rings = [ctx.local_xy(ll[:, 0], ll[:, 1], f"{fld}.latlon")]
    else:
        assert s.geojson is not None  # one of the three, checked by the schema
        path = Path(s.geojson)
        if not path.is_absolute() and ctx.base_dir is not None and not path.exists():
            path = Path(ctx.base_dir) / path
        ctx.need_frame(f"{fld}.geojson")
        for poly in read_geojson_polygons(path, s.where, f"{fld}.geojson"):
            for r in _rings_of(poly):
                rings.append(ctx.local_xy(r[:, 1], r[:, 0], f"{fld}.geojson"))
    return PolygonPrism(tuple(rings), z0, z1, d, surface)
