"""Geometric obstacle primitives: their geometry, description, and rasterization into a voxel grid.

Every primitive offers an exact (or, for the ellipsoid interior, bounded)
*signed distance* ``signed_distance(x, y, z)`` in metres -- negative inside --
that broadcasts over numpy arrays.  The same function serves the clearance
metric (points), the occupancy rasterization and the surface-distance safety
field (grid blocks given as broadcast 1-D axes), so there is one geometry.

Each primitive also describes itself, so no other module switches on its kind:
``to_spec()`` (the scenario form, a plain dict), ``mesh()`` (vertices and
triangles for plots), ``describe()`` (one line of text) and ``volume_m3()``.
:func:`obstacle_from_spec` is the one way from a scenario entry to a primitive.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numba import njit

from ..errors import InputError
from ..formatting import fmt_point
from .geo_obstacles import GEO_TYPES, GeoContext, geo_obstacle_from_spec
from .grid import VoxelGrid

#: Latitude-longitude segments of sphere/ellipsoid meshes (vertices = (U + 1) * (V + 1)).
SPHERE_SEGMENTS = (36, 18)
#: Segments around a cylinder.
CYLINDER_SEGMENTS = 48

Mesh = tuple[np.ndarray, np.ndarray]


@njit(cache=True)
def _ellipsoid_sd(x, y, z, c, a, iterations, beyond):
    """Signed distance to an axis-aligned ellipsoid (exact outside; see Ellipsoid).

    A point whose distance is surely above ``beyond`` (metres; ``inf``: none) gets ``inf``
    without the root finding: the distance outside is at least ``(k - 1) min(a)`` (the
    ellipsoid grown by that ball lies inside its ``k``-scaled copy, on whose surface the
    point is) and at least ``|p - c| - max(a)``.
    """
    n = x.shape[0]
    out = np.empty(n)
    a0, a1, a2 = a[0], a[1], a[2]
    amin = min(a0, min(a1, a2))
    amax = max(a0, max(a1, a2))
    for i in range(n):
        p0 = abs(x[i] - c[0])
        p1 = abs(y[i] - c[1])
        p2 = abs(z[i] - c[2])
        k = np.sqrt((p0 / a0) ** 2 + (p1 / a1) ** 2 + (p2 / a2) ** 2)
        if k <= 1.0:
            out[i] = -(1.0 - k) * amin
            continue
        if (k - 1.0) * amin > beyond or np.sqrt(p0 * p0 + p1 * p1 + p2 * p2) - amax > beyond:
            out[i] = np.inf
            continue
        # root t > 0 of F(t) = sum (a_j p_j / (t + a_j^2))^2 - 1: F is convex and decreasing,
        # so Newton from t = 0 (F > 0) converges monotonically from the left.
        t = 0.0
        for _ in range(iterations):
            q0 = a0 * p0 / (t + a0 * a0)
            q1 = a1 * p1 / (t + a1 * a1)
            q2 = a2 * p2 / (t + a2 * a2)
            f = q0 * q0 + q1 * q1 + q2 * q2 - 1.0
            if f <= 1e-12:
                break
            df = -2.0 * (q0 * q0 / (t + a0 * a0) + q1 * q1 / (t + a1 * a1) + q2 * q2 / (t + a2 * a2))
            t -= f / df
        d0 = p0 - a0 * a0 * p0 / (t + a0 * a0)
        d1 = p1 - a1 * a1 * p1 / (t + a1 * a1)
        d2 = p2 - a2 * a2 * p2 / (t + a2 * a2)
        out[i] = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    return out


@njit(cache=True, inline="always")
def _box_sd1(qx, qy, qz):
    """Signed distance of a box from the per-axis excess ``|p - c| - h`` (the numpy form's operations)."""
    ox = max(qx, 0.0)
    oy = max(qy, 0.0)
    oz = max(qz, 0.0)
    return np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(max(qx, qy), qz), 0.0)


@njit(cache=True)
def _box_sd(x, y, z, c, h):
    """:meth:`Box.signed_distance` at 1-D points: the same operations in the same order, compiled."""
    n = x.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = _box_sd1(abs(x[i] - c[0]) - h[0], abs(y[i] - c[1]) - h[1], abs(z[i] - c[2]) - h[2])
    return out


@njit(cache=True)
def _box_sd_grid(x, y, z, c, h):
    """:meth:`Box.signed_distance` on the grid ``x (nx, 1, 1) x y (1, ny, 1) x z (1, 1, nz)`` (1-D axes given)."""
    out = np.empty((x.shape[0], y.shape[0], z.shape[0]))
    for i in range(x.shape[0]):
        qx = abs(x[i] - c[0]) - h[0]
        for j in range(y.shape[0]):
            qy = abs(y[j] - c[1]) - h[1]
            for k in range(z.shape[0]):
                out[i, j, k] = _box_sd1(qx, qy, abs(z[k] - c[2]) - h[2])
    return out


def _grid_axes(x, y, z) -> bool:
    """True for float64 axes shaped ``(nx, 1, 1)``, ``(1, ny, 1)``, ``(1, 1, nz)`` (a block of voxel centres)."""
    arrs = (x, y, z)
    if not all(isinstance(v, np.ndarray) and v.dtype == np.float64 and v.ndim == 3 for v in arrs):
        return False
    return all(v.shape[b] == 1 for a, v in enumerate(arrs) for b in range(3) if b != a)


def _ellipsoid_mesh(centre, radii, segments: tuple[int, int] = SPHERE_SEGMENTS) -> Mesh:
    """Latitude-longitude mesh of an axis-aligned ellipsoid: vertices (V, 3), triangles (T, 3)."""
    nu, nv = segments
    u = np.linspace(0.0, 2 * np.pi, nu + 1)
    v = np.linspace(0.0, np.pi, nv + 1)
    U, V = np.meshgrid(u, v, indexing="ij")
    c, r = np.asarray(centre, float), np.asarray(radii, float)
    P = np.stack([c[0] + r[0] * np.cos(U) * np.sin(V), c[1] + r[1] * np.sin(U) * np.sin(V),
                  c[2] + r[2] * np.cos(V)], axis=-1).reshape(-1, 3)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b, cc, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    T = np.concatenate([np.stack([a, b, cc], -1).reshape(-1, 3), np.stack([a, cc, d], -1).reshape(-1, 3)])
    return P, T


def box_mesh(lo, hi) -> Mesh:
    """The 8 vertices and 12 triangles of the axis-aligned box ``lo``..``hi`` (metres)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    P = np.array([[(hi if (n >> k) & 1 else lo)[k] for k in range(3)] for n in range(8)])
    # vertex n has x from bit 0, y from bit 1, z from bit 2
    T = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6],   # z = lo, z = hi
                  [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],   # y = lo, y = hi
                  [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])  # x = lo, x = hi
    return P, T


def _cylinder_mesh(centre_xy, radius: float, z_min: float, z_max: float, n: int = CYLINDER_SEGMENTS) -> Mesh:
    """Side and caps of a vertical cylinder: vertices (2n + 2, 3), triangles (4n, 3)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    x = centre_xy[0] + radius * np.cos(t)
    y = centre_xy[1] + radius * np.sin(t)
    bottom = np.column_stack([x, y, np.full(n, z_min)])
    top = np.column_stack([x, y, np.full(n, z_max)])
    P = np.vstack([bottom, top, [[centre_xy[0], centre_xy[1], z_min], [centre_xy[0], centre_xy[1], z_max]]])
    i = np.arange(n)
    j = (i + 1) % n
    cb, ct = 2 * n, 2 * n + 1
    T = np.concatenate([np.column_stack([i, j, n + i]), np.column_stack([j, n + j, n + i]),
                        np.column_stack([np.full(n, cb), j, i]), np.column_stack([np.full(n, ct), n + i, n + j])])
    return P, T


def _sphere_segments(segments: int | None) -> tuple[int, int]:
    return SPHERE_SEGMENTS if segments is None else (int(segments), max(int(segments) // 2, 2))


def _field(spec: Any, name: str) -> Any:
    """Attribute ``name`` of a scenario obstacle entry (a pydantic spec or a plain mapping)."""
    return spec[name] if isinstance(spec, Mapping) else getattr(spec, name)


class Obstacle(Protocol):
    """What the world, the plots and the generator need of an obstacle."""

    @property
    def kind(self) -> str: ...

    def signed_distance(self, x, y, z) -> np.ndarray: ...

    def aabb(self) -> tuple[np.ndarray, np.ndarray]: ...

    @property
    def centre(self) -> np.ndarray: ...

    def to_spec(self) -> dict[str, Any]: ...

    def mesh(self, segments: int | None = None) -> Mesh: ...

    def describe(self) -> str: ...

    def volume_m3(self) -> float: ...


@dataclass(frozen=True)
class Sphere:
    center: tuple[float, float, float]
    radius: float
    kind: str = "sphere"

    @property
    def centre(self) -> np.ndarray:
        return np.asarray(self.center, dtype=np.float64)

    def signed_distance(self, x, y, z):
        c = self.center
        return np.sqrt((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) - self.radius

    def aabb(self):
        c = self.centre
        return c - self.radius, c + self.radius

    @classmethod
    def from_spec(cls, spec: Any) -> Sphere:
        """The sphere of a scenario entry ``{type: sphere, center: [x, y, z], radius: r}``."""
        return cls(tuple(_field(spec, "center")), float(_field(spec, "radius")))

    def to_spec(self) -> dict[str, Any]:
        """The scenario form of this sphere."""
        return {"type": "sphere", "center": list(self.center), "radius": self.radius}

    def mesh(self, segments: int | None = None) -> Mesh:
        """Latitude-longitude mesh (``segments`` around, default :data:`SPHERE_SEGMENTS`)."""
        return _ellipsoid_mesh(self.center, (self.radius,) * 3, _sphere_segments(segments))

    def describe(self) -> str:
        """One line: centre and radius, metres."""
        return f"sphere centre {fmt_point(self.center)} m, radius {self.radius:g} m"

    def volume_m3(self) -> float:
        """Volume, cubic metres."""
        return 4.0 / 3.0 * math.pi * self.radius ** 3


@dataclass(frozen=True)
class Box:
    """Axis-aligned box from ``min`` to ``max`` corner (metres)."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]
    kind: str = "box"

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (np.asarray(self.min, float) + np.asarray(self.max, float))

    def signed_distance(self, x, y, z):
        c = self.centre
        h = 0.5 * (np.asarray(self.max, float) - np.asarray(self.min, float))
        if all(isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype == np.float64 for v in (x, y, z)) \
                and x.shape == y.shape == z.shape:
            return _box_sd(x, y, z, c, h)  # points: compiled, the same values
        if _grid_axes(x, y, z):
            return _box_sd_grid(x.ravel(), y.ravel(), z.ravel(), c, h)  # a block of voxel centres: compiled
        qx = np.abs(x - c[0]) - h[0]
        qy = np.abs(y - c[1]) - h[1]
        qz = np.abs(z - c[2]) - h[2]
        outside = np.sqrt(np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2)
        inside = np.minimum(np.maximum(np.maximum(qx, qy), qz), 0.0)
        return outside + inside

    def aabb(self):
        return np.asarray(self.min, float), np.asarray(self.max, float)

    @classmethod
    def from_spec(cls, spec: Any) -> Box:
        """The box of a scenario entry ``{type: box, min: [x, y, z], max: [x, y, z]}``."""
        return cls(tuple(_field(spec, "min")), tuple(_field(spec, "max")))

    def to_spec(self) -> dict[str, Any]:
        """The scenario form of this box."""
        return {"type": "box", "min": list(self.min), "max": list(self.max)}

    def mesh(self, segments: int | None = None) -> Mesh:
        """The 8 corners and 12 triangles (``segments`` is ignored)."""
        return box_mesh(self.min, self.max)

    def describe(self) -> str:
        """One line: the two corners, metres."""
        return f"box {fmt_point(self.min)} .. {fmt_point(self.max)} m"

    def volume_m3(self) -> float:
        """Volume, cubic metres."""
        return math.prod(b - a for a, b in zip(self.min, self.max, strict=True))


@dataclass(frozen=True)
class Cylinder:
    """Vertical (z-axis) cylinder: circle ``center`` (x, y), ``radius``, from ``z_min`` to ``z_max``."""

    center: tuple[float, float]
    radius: float
    z_min: float
    z_max: float
    kind: str = "cylinder"

    @property
    def centre(self) -> np.ndarray:
        return np.array([self.center[0], self.center[1], 0.5 * (self.z_min + self.z_max)])

    def signed_distance(self, x, y, z):
        dr = np.sqrt((x - self.center[0]) ** 2 + (y - self.center[1]) ** 2) - self.radius
        dz = np.abs(z - 0.5 * (self.z_min + self.z_max)) - 0.5 * (self.z_max - self.z_min)
        outside = np.sqrt(np.maximum(dr, 0) ** 2 + np.maximum(dz, 0) ** 2)
        return outside + np.minimum(np.maximum(dr, dz), 0.0)

    def aabb(self):
        lo = np.array([self.center[0] - self.radius, self.center[1] - self.radius, self.z_min])
        hi = np.array([self.center[0] + self.radius, self.center[1] + self.radius, self.z_max])
        return lo, hi

    @classmethod
    def from_spec(cls, spec: Any) -> Cylinder:
        """The cylinder of a scenario entry ``{type: cylinder, center: [x, y], radius, z_min, z_max}``."""
        return cls(tuple(_field(spec, "center")), float(_field(spec, "radius")), float(_field(spec, "z_min")),
                   float(_field(spec, "z_max")))

    def to_spec(self) -> dict[str, Any]:
        """The scenario form of this cylinder."""
        return {"type": "cylinder", "center": list(self.center), "radius": self.radius, "z_min": self.z_min,
                "z_max": self.z_max}

    def mesh(self, segments: int | None = None) -> Mesh:
        """Side and caps (``segments`` around, default :data:`CYLINDER_SEGMENTS`)."""
        return _cylinder_mesh(self.center, self.radius, self.z_min, self.z_max,
                              CYLINDER_SEGMENTS if segments is None else int(segments))

    def describe(self) -> str:
        """One line: axis, radius and height range, metres."""
        return (f"cylinder axis {fmt_point(self.center)} m, radius {self.radius:g} m, "
                f"z {self.z_min:g} .. {self.z_max:g} m")

    def volume_m3(self) -> float:
        """Volume, cubic metres."""
        return math.pi * self.radius ** 2 * (self.z_max - self.z_min)


@dataclass(frozen=True)
class Ellipsoid:
    """Axis-aligned ellipsoid with semi-axes ``radii`` (metres).

    The distance outside is exact: the root ``t`` of
    ``sum((a_i y_i / (t + a_i^2))^2) = 1`` (Eberly, "Distance from a point to
    an ellipse, an ellipsoid, or a hyperellipsoid") found by monotone Newton
    iteration, compiled.  Inside, ``-(1 - |p/a|) * min(a)`` is returned: negative, exact
    on the surface and at the centre, and only used to mean "inside".
    """

    center: tuple[float, float, float]
    radii: tuple[float, float, float]
    kind: str = "ellipsoid"
    _iterations: int = 50

    @property
    def centre(self) -> np.ndarray:
        return np.asarray(self.center, dtype=np.float64)

    def signed_distance(self, x, y, z):
        return self.distance_within(x, y, z, np.inf)

    def distance_within(self, x, y, z, beyond_m: float) -> np.ndarray:
        """:meth:`signed_distance` where it may be at most ``beyond_m`` (metres); ``inf`` where it is surely more.

        The root finding is skipped at points a cheap lower bound puts farther than
        ``beyond_m`` (the safety field needs no distance past its cut-off).
        """
        x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
        out = _ellipsoid_sd(np.ascontiguousarray(x).ravel(), np.ascontiguousarray(y).ravel(),
                            np.ascontiguousarray(z).ravel(), np.asarray(self.center, float),
                            np.asarray(self.radii, float), self._iterations, float(beyond_m))
        return out.reshape(x.shape)

    def aabb(self):
        c = self.centre
        r = np.asarray(self.radii, dtype=np.float64)
        return c - r, c + r

    @classmethod
    def from_spec(cls, spec: Any) -> Ellipsoid:
        """The ellipsoid of a scenario entry ``{type: ellipsoid, center: [x, y, z], radii: [a, b, c]}``."""
        return cls(tuple(_field(spec, "center")), tuple(_field(spec, "radii")))

    def to_spec(self) -> dict[str, Any]:
        """The scenario form of this ellipsoid."""
        return {"type": "ellipsoid", "center": list(self.center), "radii": list(self.radii)}

    def mesh(self, segments: int | None = None) -> Mesh:
        """Latitude-longitude mesh (``segments`` around, default :data:`SPHERE_SEGMENTS`)."""
        return _ellipsoid_mesh(self.center, self.radii, _sphere_segments(segments))

    def describe(self) -> str:
        """One line: centre and semi-axes, metres."""
        return f"ellipsoid centre {fmt_point(self.center)} m, radii {fmt_point(self.radii)} m"

    def volume_m3(self) -> float:
        """Volume, cubic metres."""
        return 4.0 / 3.0 * math.pi * math.prod(self.radii)


#: Obstacle classes by their scenario ``type``.
OBSTACLE_TYPES: dict[str, Any] = {c.kind: c for c in (Sphere, Box, Cylinder, Ellipsoid)}


def obstacle_from_spec(spec: Any, context: GeoContext | None = None, fld: str = "world.obstacles") -> Obstacle:
    """The primitive of one scenario obstacle entry (a pydantic spec or a mapping with ``type``).

    Parameters
    ----------
    spec : ObstacleSpec or mapping
        ``type`` is one of ``sphere``, ``box``, ``cylinder``, ``ellipsoid`` (metres) or a
        geographic one, ``polygon``, ``circle``, ``hazard`` (:mod:`ftastar.world.geo_spec`).
    context : GeoContext, optional
        The frame, grid and data directory the geographic types are converted with.
    fld : str
        The field named in errors.

    Returns
    -------
    Obstacle
    """
    kind = _field(spec, "type")
    if kind in GEO_TYPES:
        return geo_obstacle_from_spec(spec, context, fld)
    cls = OBSTACLE_TYPES.get(kind)
    if cls is None:
        raise InputError(fld, f"unknown obstacle type {kind!r}; allowed: {', '.join((*OBSTACLE_TYPES, *GEO_TYPES))}")
    return cls.from_spec(spec)


def obstacles_from_specs(specs: Iterable[Any], grid: VoxelGrid | None = None, terrain: Any = None,
                         base_dir: str | None = None, scenario: Any = None) -> list[Obstacle]:
    """Every obstacle of a world's ``obstacles`` list, the geographic entries in the world's local frame.

    Parameters
    ----------
    specs : iterable of obstacle specs
    grid : VoxelGrid, optional
        The grid of the world being built (the whole water column of a depth-less polygon).
    terrain : Terrain, optional
        Its terrain (a geographic terrain fixes the frame).
    base_dir : str, optional
        Directory relative GeoJSON paths are resolved against (the scenario's).
    scenario : Scenario, optional
        Its ``datum`` gives the frame of a world without a geographic terrain.
    """
    out: list[Obstacle] = []
    ctx: GeoContext | None = None
    for i, s in enumerate(specs):
        if _field(s, "type") in GEO_TYPES and ctx is None:
            ctx = GeoContext.of(grid, terrain, base_dir, scenario)
        out.append(obstacle_from_spec(s, ctx, f"world.obstacles[{i}]"))
    return out


def signed_distance_points(obstacles: Iterable[Obstacle], points_m) -> np.ndarray:
    """Minimum signed distance from each point to any obstacle (inf if none)."""
    p = np.atleast_2d(np.asarray(points_m, dtype=np.float64))
    d = np.full(len(p), np.inf)
    for ob in obstacles:
        d = np.minimum(d, ob.signed_distance(p[:, 0], p[:, 1], p[:, 2]))
    return d


def voxel_range(grid: VoxelGrid, lo_m, hi_m) -> tuple[np.ndarray, np.ndarray]:
    """Voxel index range ``lo .. hi - 1`` (int64 (3,) each, clipped to the grid) whose centres may lie in a box.

    Half a voxel wider than the box on each side; empty when ``hi <= lo`` on an axis.
    """
    # clip in float before converting: a coordinate of 1e19 m (or 1e300) must not overflow int64
    # and wrap around to a negative index, which would drop the obstacle
    shape = np.asarray(grid.shape, dtype=np.float64)
    lo_f = np.floor((np.asarray(lo_m, dtype=np.float64) - grid.origin) / grid.resolution - 0.5)
    hi_f = np.ceil((np.asarray(hi_m, dtype=np.float64) - grid.origin) / grid.resolution + 0.5)
    lo = np.clip(np.where(np.isnan(lo_f), 0.0, lo_f), 0.0, shape).astype(np.int64)
    hi = np.clip(np.where(np.isnan(hi_f), shape, hi_f), 0.0, shape).astype(np.int64)
    return lo, hi


def iter_blocks(grid: VoxelGrid, lo_m, hi_m, max_block_voxels: int = 4_000_000,
                window: tuple[np.ndarray, np.ndarray] | None = None) -> Iterator[tuple]:
    """Voxel index slabs covering the world box ``[lo_m, hi_m]`` (clipped to the grid).

    Yields ``(sl, xs, ys, zs)``: an index tuple of slices into the unpadded grid and
    the broadcast-shaped centre coordinates of that slab, in x slabs of at most
    ``max_block_voxels`` voxels, so memory stays bounded for large obstacles.
    ``window = (lo, hi)`` (voxel indices) clips the slabs further: a block of the
    block store gets exactly the voxels, and centre coordinates, of the whole grid's.
    """
    lo, hi = voxel_range(grid, lo_m, hi_m)
    if window is not None:
        lo = np.maximum(lo, window[0])
        hi = np.minimum(hi, window[1])
    if np.any(hi <= lo):
        return
    ys = grid.axis_centres(1, lo[1], hi[1])[None, :, None]
    zs = grid.axis_centres(2, lo[2], hi[2])[None, None, :]
    plane = (hi[1] - lo[1]) * (hi[2] - lo[2])
    step = max(1, max_block_voxels // max(plane, 1))
    for i0 in range(lo[0], hi[0], step):
        i1 = min(i0 + step, hi[0])
        xs = grid.axis_centres(0, i0, i1)[:, None, None]
        yield (slice(i0, i1), slice(lo[1], hi[1]), slice(lo[2], hi[2])), xs, ys, zs


def rasterize(grid: VoxelGrid, obstacles: Iterable[Obstacle], out: np.ndarray, inflate_m: float = 0.0) -> None:
    """Mark voxels whose centre lies within ``inflate_m`` of an obstacle.

    ``out`` is an unpadded ``(nx, ny, nz)`` view (uint8 or bool), set to 1 where
    ``signed_distance(centre) <= inflate_m``.  Work is per obstacle bounding box,
    vectorised over x slabs.
    """
    for ob in obstacles:
        lo, hi = ob.aabb()
        for sl, xs, ys, zs in iter_blocks(grid, lo - inflate_m, hi + inflate_m):
            hit = ob.signed_distance(xs, ys, zs) <= inflate_m
            out[sl] |= hit.astype(out.dtype)
