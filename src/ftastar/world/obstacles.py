"""Geometric obstacle primitives and their rasterization into a voxel grid.

Every primitive offers an exact (or, for the ellipsoid interior, bounded)
*signed distance* ``signed_distance(x, y, z)`` in metres -- negative inside --
that broadcasts over numpy arrays.  The same function serves the clearance
metric (points), the occupancy rasterization and the surface-distance safety
field (grid blocks given as broadcast 1-D axes), so there is one geometry.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit

from .grid import VoxelGrid


@njit(cache=True)
def _ellipsoid_sd(x, y, z, c, a, iterations):
    """Signed distance to an axis-aligned ellipsoid (exact outside; see Ellipsoid)."""
    n = x.shape[0]
    out = np.empty(n)
    a0, a1, a2 = a[0], a[1], a[2]
    amin = min(a0, min(a1, a2))
    for i in range(n):
        p0 = abs(x[i] - c[0])
        p1 = abs(y[i] - c[1])
        p2 = abs(z[i] - c[2])
        k = np.sqrt((p0 / a0) ** 2 + (p1 / a1) ** 2 + (p2 / a2) ** 2)
        if k <= 1.0:
            out[i] = -(1.0 - k) * amin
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


class Obstacle(Protocol):
    """What the world needs of an obstacle."""

    kind: str

    def signed_distance(self, x, y, z) -> np.ndarray: ...

    def aabb(self) -> tuple[np.ndarray, np.ndarray]: ...

    @property
    def centre(self) -> np.ndarray: ...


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
        qx = np.abs(x - c[0]) - h[0]
        qy = np.abs(y - c[1]) - h[1]
        qz = np.abs(z - c[2]) - h[2]
        outside = np.sqrt(np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2)
        inside = np.minimum(np.maximum(np.maximum(qx, qy), qz), 0.0)
        return outside + inside

    def aabb(self):
        return np.asarray(self.min, float), np.asarray(self.max, float)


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
        x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
        out = _ellipsoid_sd(np.ascontiguousarray(x).ravel(), np.ascontiguousarray(y).ravel(),
                            np.ascontiguousarray(z).ravel(), np.asarray(self.center, float),
                            np.asarray(self.radii, float), self._iterations)
        return out.reshape(x.shape)

    def aabb(self):
        c = self.centre
        r = np.asarray(self.radii, dtype=np.float64)
        return c - r, c + r


def signed_distance_points(obstacles: Iterable[Obstacle], points_m) -> np.ndarray:
    """Minimum signed distance from each point to any obstacle (inf if none)."""
    p = np.atleast_2d(np.asarray(points_m, dtype=np.float64))
    d = np.full(len(p), np.inf)
    for ob in obstacles:
        d = np.minimum(d, ob.signed_distance(p[:, 0], p[:, 1], p[:, 2]))
    return d


def iter_blocks(grid: VoxelGrid, lo_m, hi_m, max_block_voxels: int = 4_000_000) -> Iterator[tuple]:
    """Voxel index slabs covering the world box ``[lo_m, hi_m]`` (clipped to the grid).

    Yields ``(sl, xs, ys, zs)``: an index tuple of slices into the unpadded grid and
    the broadcast-shaped centre coordinates of that slab, in x slabs of at most
    ``max_block_voxels`` voxels, so memory stays bounded for large obstacles.
    """
    lo = np.maximum(np.floor((np.asarray(lo_m) - grid.origin) / grid.resolution - 0.5).astype(int), 0)
    hi = np.minimum(np.ceil((np.asarray(hi_m) - grid.origin) / grid.resolution + 0.5).astype(int), grid.shape)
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
