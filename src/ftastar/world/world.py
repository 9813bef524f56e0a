"""The world: a voxel grid, its obstacles, and the inflated occupancy planners search.

``build_world`` turns a validated :class:`~ftastar.world.scenario.WorldSpec` into a
:class:`World`.  Obstacles are rasterized twice: *raw* (the obstacle itself,
for plots and voxel-map clearance) and *inflated* by the vehicle's envelope
(radius + safety margin, plus the voxel half-diagonal when ``conservative``),
which is what every planner treats as blocked.  With conservative inflation any
point of a segment that touches only free voxels is at least
``radius + margin`` from every obstacle surface.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .grid import VoxelGrid, check_memory
from .movingai import VoxelMap, read_3dmap
from .obstacles import Box, Cylinder, Ellipsoid, Obstacle, Sphere, rasterize, signed_distance_points
from .scenario import WorldSpec
from .validity import Occupancy, make_occupancy, points_free, segment_free, segments_free


def obstacle_from_spec(spec) -> Obstacle:
    t = spec.type
    if t == "sphere":
        return Sphere(tuple(spec.center), float(spec.radius))
    if t == "box":
        return Box(tuple(spec.min), tuple(spec.max))
    if t == "cylinder":
        return Cylinder(tuple(spec.center), float(spec.radius), float(spec.z_min), float(spec.z_max))
    if t == "ellipsoid":
        return Ellipsoid(tuple(spec.center), tuple(spec.radii))
    raise InputError("world.obstacles", f"unknown obstacle type {t!r}")  # pragma: no cover


@dataclass
class World:
    """A planning world.

    Attributes
    ----------
    grid : VoxelGrid
    obstacles : list of Obstacle
        Analytic primitives (not inflated), metres.
    blocked_raw : ndarray uint8, padded
        1 where a voxel centre lies inside an obstacle (or the voxel map / seabed).
    blocked : ndarray uint8, padded
        The inflated occupancy every planner treats as blocked.
    inflation_m : float
        Distance by which obstacles were grown, metres.
    """

    grid: VoxelGrid
    obstacles: list
    blocked_raw: np.ndarray
    blocked: np.ndarray
    inflation_m: float
    voxel_map: VoxelMap | None = None
    terrain: object | None = None
    timings: dict = field(default_factory=dict)
    _voxel_tree: object | None = None
    _occupancy: tuple | None = None  # (the blocked array it was built from, Occupancy)

    # ---------------------------------------------------------- validity
    @property
    def occupancy(self) -> Occupancy:
        """The inflated occupancy as one :class:`~ftastar.world.validity.Occupancy` (built once, a view).

        Compiled planners take this object; the search space is
        :func:`ftastar.search.space_for(world) <ftastar.search.space_for>`.
        """
        if self._occupancy is None or self._occupancy[0] is not self.blocked:
            self._occupancy = (self.blocked, make_occupancy(self.grid, self.blocked))
        return self._occupancy[1]

    def is_free(self, points_m) -> np.ndarray:
        """True where a point's voxel is free in the inflated grid (outside = blocked)."""
        P = np.ascontiguousarray(np.atleast_2d(np.asarray(points_m, dtype=np.float64)))
        return points_free(self.occupancy, P)

    def segment_free(self, p_m, q_m) -> bool:
        """True if the straight segment p -> q (metres) touches only free (inflated-grid) voxels."""
        return bool(segment_free(self.occupancy, np.asarray(p_m, dtype=np.float64),
                                 np.asarray(q_m, dtype=np.float64)))

    def polyline_free(self, points_m) -> bool:
        """True if every segment of a polyline touches only free (inflated-grid) voxels."""
        P = np.ascontiguousarray(points_m, dtype=np.float64)
        if len(P) < 2:
            return bool(np.all(self.is_free(P)))
        return bool(np.all(segments_free(self.occupancy, P[:-1], P[1:])))

    # ---------------------------------------------------------- clearance
    def clearance(self, points_m) -> np.ndarray:
        """Distance from each point to the nearest (un-inflated) obstacle surface, metres.

        Exact for analytic primitives; for voxel maps the distance to the nearest
        blocked voxel box; for terrain the terrain's own distance.  Negative (or 0
        for voxel maps) inside an obstacle; ``inf`` where the world has none.
        """
        P = np.atleast_2d(np.asarray(points_m, dtype=np.float64))
        d = signed_distance_points(self.obstacles, P)
        if self.voxel_map is not None:
            d = np.minimum(d, self._voxel_clearance(P))
        if self.terrain is not None:
            d = np.minimum(d, self.terrain.clearance(P))
        return d

    def _voxel_clearance(self, P: np.ndarray) -> np.ndarray:
        from scipy.spatial import cKDTree

        if self._voxel_tree is None:
            raw = self.voxel_map.blocked
            # only surface voxels matter for distances from outside
            inner = raw.copy()
            inner[1:-1, 1:-1, 1:-1] &= (
                raw[:-2, 1:-1, 1:-1] & raw[2:, 1:-1, 1:-1] & raw[1:-1, :-2, 1:-1]
                & raw[1:-1, 2:, 1:-1] & raw[1:-1, 1:-1, :-2] & raw[1:-1, 1:-1, 2:]
            )
            inner[[0, -1], :, :] = False
            inner[:, [0, -1], :] = False
            inner[:, :, [0, -1]] = False
            surf = np.argwhere(raw & ~inner)
            if len(surf) == 0:
                return np.full(len(P), np.inf)
            self._voxel_tree = (cKDTree(self.grid.voxel_to_world(surf)), surf)
        tree, surf = self._voxel_tree
        k = min(8, len(surf))
        _, idx = tree.query(P, k=k)
        idx = np.asarray(idx).reshape(len(P), k)
        lo = self.grid.origin + surf[idx] * self.grid.resolution
        hi = lo + self.grid.resolution
        gap = np.maximum(np.maximum(lo - P[:, None, :], P[:, None, :] - hi), 0.0)
        return np.sqrt((gap**2).sum(-1)).min(axis=1)

    # ---------------------------------------------------------- endpoints
    def check_endpoint(self, which: str, p_m) -> np.ndarray:
        """Raise InputError unless ``p_m`` is inside the world and in a free voxel."""
        p = np.asarray(p_m, dtype=np.float64)
        if not bool(self.grid.contains(p)[0]):
            raise InputError(
                which,
                f"{_fmt(p)} lies outside the world box {_fmt(self.grid.origin)}..{_fmt(self.grid.upper_m)} m",
            )
        if not bool(self.is_free(p[None])[0]):
            c = float(self.clearance(p[None])[0])
            near, dist = self.nearest_free(p)
            where = f"the nearest free voxel centre is {dist:.1f} m away at {_fmt(near)}" if near is not None else "no free voxel nearby"
            inside = "inside an obstacle" if c <= 0 else f"inside the inflated obstacle zone (clearance {c:.2f} m < {self.inflation_m:.2f} m required)"
            raise InputError(which, f"{_fmt(p)} lies {inside}; {where}")
        return p

    def nearest_free(self, p_m, max_radius_vox: int = 64):
        """Nearest free voxel centre to a point (searching a cube of growing size)."""
        c = self.grid.world_to_voxel(np.asarray(p_m)[None])[0]
        free = VoxelGrid.interior(self.blocked) == 0
        r = 2
        while r <= max_radius_vox:
            lo = np.maximum(c - r, 0)
            hi = np.minimum(c + r + 1, self.grid.shape)
            sub = np.argwhere(free[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]) + lo
            if len(sub):
                pts = self.grid.voxel_to_world(sub)
                d = np.linalg.norm(pts - p_m, axis=1)
                i = int(np.argmin(d))
                if d[i] <= r * self.grid.resolution.min():
                    return pts[i], float(d[i])
            r *= 2
        return None, float("inf")


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:g}" for x in np.asarray(v, dtype=float)) + ")"


def inflation_radius(vehicle_radius_m: float, safety_margin_m: float, grid: VoxelGrid, conservative: bool) -> float:
    """Obstacle growth used for the planners' occupancy, metres."""
    r = float(vehicle_radius_m) + float(safety_margin_m)
    return r + grid.voxel_half_diagonal_m if conservative and r > 0 else r


def build_world(
    spec: WorldSpec,
    vehicle_radius_m: float = 0.0,
    safety_margin_m: float = 0.0,
    conservative: bool = True,
    base_dir: str | None = None,
    with_field: bool = True,
) -> World:
    """Build a :class:`World` from a world spec.

    Parameters
    ----------
    spec : WorldSpec
    vehicle_radius_m, safety_margin_m : float
        The vehicle envelope; obstacles grow by their sum (see module docs).
    conservative : bool
        Add the voxel half-diagonal to the growth so that continuous segments
        through free voxels keep the full clearance.
    base_dir : str, optional
        Directory that relative data paths (voxel maps, terrain) are resolved against.
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    vmap = None
    terrain = None
    if spec.voxel_map is not None:
        from pathlib import Path

        path = Path(spec.voxel_map)
        if not path.is_absolute() and base_dir is not None and not path.exists():
            path = Path(base_dir) / path
        vmap = read_3dmap(path)
        grid = VoxelGrid(spec.origin, spec.resolution_xyz, vmap.shape)
    elif spec.terrain is not None:
        from .terrain import terrain_grid

        terrain, grid = terrain_grid(spec, base_dir)
    else:
        grid = VoxelGrid.from_size(spec.size, spec.resolution_xyz, spec.origin)
    check_memory(grid, "world.resolution", with_field=with_field)
    timings["load_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    obstacles = [obstacle_from_spec(o) for o in spec.obstacles]
    raw = grid.new_padded(np.uint8, 0, border=1)
    raw_in = VoxelGrid.interior(raw)
    if vmap is not None:
        raw_in |= vmap.blocked.astype(np.uint8)
    if terrain is not None:
        terrain.rasterize(grid, raw_in, 0.0, raw=True)
    rasterize(grid, obstacles, raw_in, 0.0)
    timings["rasterize_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    infl = inflation_radius(vehicle_radius_m, safety_margin_m, grid, conservative)
    if infl > 0 or terrain is not None:
        blocked = raw.copy()
        b_in = VoxelGrid.interior(blocked)
        if infl > 0:
            rasterize(grid, obstacles, b_in, infl)
        if terrain is not None:
            # the terrain's rasterization is conservative over each voxel footprint by itself, and adds
            # the minimum altitude and depth bounds even for a point vehicle
            terrain.rasterize(grid, b_in, float(vehicle_radius_m) + float(safety_margin_m), raw=False)
        if infl > 0 and vmap is not None and vmap.blocked.any():
            from scipy.ndimage import distance_transform_edt

            d = distance_transform_edt(~vmap.blocked, sampling=grid.resolution)
            # centre-to-centre distance; a blocked voxel's face is half a voxel nearer
            b_in |= (d <= infl + 0.5 * grid.resolution.min()).astype(np.uint8)
            del d
    else:
        blocked = raw
    timings["inflate_s"] = time.perf_counter() - t0
    return World(grid, obstacles, raw, blocked, infl, vmap, terrain, timings)
