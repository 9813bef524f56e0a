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

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..formatting import fmt_point
from .grid import VoxelGrid, check_memory, check_memory_bytes
from .movingai import VoxelMap, read_3dmap
from .obstacles import obstacle_from_spec, obstacles_from_specs, rasterize, signed_distance_points
from .scenario import WorldSpec
from .store import BLOCK_EDGE, INDEX_BYTES_PER_BLOCK, block_counts, build_block_occupancy, dense_from_blocks, stored_bytes
from .validity import Occupancy, make_occupancy, occupancy_box, points_free, segment_free, segments_free

if TYPE_CHECKING:
    from .terrain import Terrain

__all__ = ["World", "build_world", "inflation_radius", "obstacle_from_spec"]


@dataclass
class WorldCaches:
    """Derived data a world owns, each slot named, built on demand and releasable at once.

    Attributes
    ----------
    safety_field : object or None
        The last :class:`~ftastar.fields.SafetyField` built for this world (4 bytes a voxel,
        so one at a time).
    search_spaces : dict
        Search spaces by connectivity (:func:`ftastar.search.space_for`).
    free_fraction : float or None
        Fraction of free voxels in the inflated grid (sampling planners size their trees by it).
    goal_heuristic : tuple or None
        ``(key, value)``: the last goal-dependent heuristic table a planner built for this world
        (``hybrid-ft-astar``'s obstacle-aware cost-to-go), reused while the key matches.
    current_samples : tuple or None
        ``(key, BlockCurrent)``: the last current sampled in this world's blocks
        (:class:`~ftastar.currents.sampling.BlockCurrent`), reused while the key matches.
    max_state_bytes : int or None
        Budget for each search space's state (``--max-memory``); None = no budget.
    max_memory_bytes : int or None
        The whole process's cap the search budget was derived from (for messages).
    """

    safety_field: object | None = None
    search_spaces: dict = field(default_factory=dict)
    free_fraction: float | None = None
    goal_heuristic: tuple | None = None
    current_samples: tuple | None = None
    max_state_bytes: int | None = None
    max_memory_bytes: int | None = None

    def clear(self) -> None:
        """Release everything (the next use rebuilds it)."""
        self.safety_field = None
        self.search_spaces.clear()
        self.free_fraction = None
        self.goal_heuristic = None
        self.current_samples = None


@dataclass
class World:
    """A planning world.

    Attributes
    ----------
    grid : VoxelGrid
    obstacles : list of Obstacle
        Analytic primitives (not inflated), metres.
    occupancy : Occupancy
        The inflated occupancy every planner treats as blocked, in the block store
        (:mod:`ftastar.world.store`; ``storage == "dense"``: one block, the padded grid).
    inflation_m : float
        Distance by which obstacles were grown, metres.
    storage : {"sparse", "dense"}
        How the occupancy is stored.
    terrain_clearance_m : float
        The vehicle radius + margin the seabed was rasterized with (metres).
    boundary_field : bool
        The world box's faces are a source of the safety field (``world.boundary_field``, D26).
    """

    grid: VoxelGrid
    obstacles: list
    occupancy: Occupancy
    inflation_m: float
    voxel_map: VoxelMap | None = None
    terrain: Terrain | None = None
    timings: dict = field(default_factory=dict)
    caches: WorldCaches = field(default_factory=WorldCaches)
    storage: str = "sparse"
    terrain_clearance_m: float = 0.0
    boundary_field: bool = False
    _blocked: np.ndarray | None = None
    _blocked_raw: np.ndarray | None = None
    _voxel_tree: tuple[Any, np.ndarray] | None = None

    # ---------------------------------------------------------- dense views
    @property
    def blocked(self) -> np.ndarray:
        """The inflated occupancy as a padded dense uint8 array (1 = blocked).

        The dense layout's own array; for a sparse world it is materialized on first use
        (1 byte a voxel: for plots, oracles and small worlds, never on a planning path).
        """
        if self._blocked is None:
            check_memory_bytes(self.grid.n_padded, "world", "a dense copy of the occupancy")
            self._blocked = dense_from_blocks(self.occupancy, self.grid)
        return self._blocked

    @property
    def blocked_raw(self) -> np.ndarray:
        """The un-inflated occupancy (obstacles, voxel map, seabed) as a padded dense uint8 array.

        Built on first use for a sparse world (plots and statistics of small worlds).
        """
        if self._blocked_raw is None:
            check_memory_bytes(self.grid.n_padded, "world", "a dense raw occupancy")
            self._blocked_raw = _raw_dense(self.grid, self.obstacles, self.voxel_map, self.terrain)
        return self._blocked_raw

    # ---------------------------------------------------------- validity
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
            assert self.voxel_map is not None, "voxel clearance of a world without a voxel map"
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
        """Raise InputError unless ``p_m`` is inside the world and in a free voxel.

        Parameters
        ----------
        which : str
            The field the point came from (``start``, ``goal``), named in the error.
        p_m : array_like, shape (3,)
            The point, metres.

        Returns
        -------
        ndarray, shape (3,)
            The point as float64.
        """
        p = np.asarray(p_m, dtype=np.float64)
        if not bool(self.grid.contains(p)[0]):
            raise InputError(
                which,
                f"{fmt_point(p)} lies outside the world box {fmt_point(self.grid.origin)}.."
                f"{fmt_point(self.grid.upper_m)} m",
            )
        if not bool(self.is_free(p[None])[0]):
            raise InputError(which, self._blocked_message(p))
        return p

    def _blocked_message(self, p: np.ndarray) -> str:
        """Why a point inside the world is not free: every number in it is what the check used."""
        c = float(self.clearance(p[None])[0])
        near, dist = self.nearest_free(p)
        where = (f"the nearest free voxel centre is {dist:.1f} m away at {fmt_point(near)}" if near is not None
                 else "no free voxel nearby")
        if c <= 0:
            return f"{fmt_point(p)} lies inside an obstacle; {where}"
        # the planners test voxel centres, and the inflation may include the voxel half-diagonal, so the
        # point's own clearance can exceed the inflation: report the voxel centre's distance too
        ijk = self.grid.world_to_voxel(p[None])[0]
        centre = self.grid.voxel_to_world(ijk[None])
        cc = float(self.clearance(centre)[0])
        if cc <= self.inflation_m:
            why = (f"lies in a voxel whose centre {fmt_point(centre[0])} is {cc:.2f} m from an obstacle surface, "
                   f"within the {self.inflation_m:.2f} m the obstacles are inflated by for the planners "
                   f"(the point itself is {c:.2f} m clear)")
        else:
            why = (f"lies in a voxel the planners treat as blocked (seabed, depth limit or voxel map; "
                   f"the point is {c:.2f} m clear of the nearest surface)")
        return f"{fmt_point(p)} {why}; {where}"

    def nearest_free(self, p_m, max_radius_vox: int = 64) -> tuple[np.ndarray | None, float]:
        """Nearest free voxel centre to a point, searching boxes of growing size.

        The box has a half-width of ``r`` of the coarsest voxels (the same number of
        voxels on every axis of an isotropic grid, more on the finer axes of an
        anisotropic one), ``r = 2, 4, ... max_radius_vox``; a free centre within
        that metric radius is the nearest.

        Returns
        -------
        (ndarray (3,) or None, float)
            The centre (metres) and its distance, or ``(None, inf)`` if none was found.
        """
        p = np.asarray(p_m, dtype=np.float64)
        c = self.grid.world_to_voxel(p[None])[0]
        res = self.grid.resolution
        shape = np.asarray(self.grid.shape)
        r = 2
        while r <= max_radius_vox:
            r_m = r * float(res.max())
            rad = np.ceil(r_m / res - 1e-9).astype(np.int64)
            lo = np.clip(c - rad, 0, shape)
            hi = np.clip(c + rad + 1, 0, shape)
            if np.any(hi <= lo):
                return None, float("inf")
            sub = np.argwhere(occupancy_box(self.occupancy, lo, hi) == 0) + lo
            if len(sub):
                pts = self.grid.voxel_to_world(sub)
                d = np.linalg.norm(pts - p, axis=1)
                i = int(np.argmin(d))
                if d[i] <= r_m:
                    return pts[i], float(d[i])
            r *= 2
        return None, float("inf")


def inflation_radius(vehicle_radius_m: float, safety_margin_m: float, grid: VoxelGrid, conservative: bool) -> float:
    """Obstacle growth used for the planners' occupancy, metres."""
    r = float(vehicle_radius_m) + float(safety_margin_m)
    return r + grid.voxel_half_diagonal_m if conservative and r > 0 else r


def _raw_dense(grid: VoxelGrid, obstacles, vmap, terrain) -> np.ndarray:
    """The padded dense raw occupancy (obstacles at distance 0, voxel map, seabed)."""
    raw = grid.new_padded(np.uint8, 0, border=1)
    raw_in = VoxelGrid.interior(raw)
    if vmap is not None:
        raw_in |= vmap.blocked.astype(np.uint8)
    if terrain is not None:
        terrain.rasterize(grid, raw_in, 0.0, raw=True)
    rasterize(grid, obstacles, raw_in, 0.0)
    return raw


def _dense_inflated(grid: VoxelGrid, obstacles, vmap, terrain, raw: np.ndarray, infl: float,
                    terrain_clearance_m: float) -> np.ndarray:
    """The padded dense inflated occupancy (the dense layout, and the oracle of the block store)."""
    if not (infl > 0 or terrain is not None):
        return raw
    blocked = raw.copy()
    b_in = VoxelGrid.interior(blocked)
    if infl > 0:
        rasterize(grid, obstacles, b_in, infl)
    if terrain is not None:
        # the terrain's rasterization is conservative over each voxel footprint by itself, and adds
        # the minimum altitude and depth bounds even for a point vehicle
        terrain.rasterize(grid, b_in, terrain_clearance_m, raw=False)
    if infl > 0 and vmap is not None and vmap.blocked.any():
        from scipy.ndimage import distance_transform_edt

        d = distance_transform_edt(~vmap.blocked, sampling=grid.resolution)
        # centre-to-centre distance; a blocked voxel's face is half a voxel nearer
        b_in |= (d <= infl + 0.5 * grid.resolution.min()).astype(np.uint8)
        del d
    return blocked


#: World storages ``build_world`` accepts.
STORAGES = ("auto", "sparse", "dense")


def build_world(
    spec: WorldSpec,
    vehicle_radius_m: float = 0.0,
    safety_margin_m: float = 0.0,
    conservative: bool = True,
    base_dir: str | None = None,
    with_field: bool = True,
    storage: str = "auto",
    scenario: Any = None,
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
    with_field : bool
        Count a dense safety field in the memory check of a dense world.
    storage : {"auto", "sparse", "dense"}
        ``sparse``: the block store (:mod:`ftastar.world.store`), cost follows the
        obstacle and seabed surfaces; ``dense``: padded arrays over the whole volume
        (the one-block layout; the oracle the tests compare the store with).
        ``auto``: dense for voxel maps (already dense data), sparse otherwise.
    scenario : Scenario, optional
        The scenario (its ``datum`` places geographic obstacles in a world without a geographic terrain).
    """
    if storage not in STORAGES:
        raise InputError("world.storage", f"must be one of {', '.join(STORAGES)}; got {storage!r}")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    vmap = None
    terrain = None
    dense = storage == "dense" or (storage == "auto" and spec.voxel_map is not None)
    if spec.voxel_map is not None:
        from pathlib import Path

        dense = True  # a voxel map is dense data already
        path = Path(spec.voxel_map)
        if not path.is_absolute() and base_dir is not None and not path.exists():
            path = Path(base_dir) / path
        origin, res = np.asarray(spec.origin, dtype=np.float64), np.asarray(spec.resolution_xyz, dtype=np.float64)
        vmap = read_3dmap(path, check=lambda shape: check_memory(
            VoxelGrid(origin, res, shape), "world.voxel_map", with_field=with_field))
        grid = VoxelGrid(origin, res, vmap.shape)
    elif spec.terrain is not None:
        from .terrain import terrain_grid

        terrain, grid = terrain_grid(spec, base_dir, with_field=with_field and dense, dense=dense)
    else:
        grid = VoxelGrid.from_size(spec.size, spec.resolution_xyz, spec.origin, field="world.size",
                                   with_field=with_field)
    if dense:
        check_memory(grid, "world.resolution", with_field=with_field)
    else:
        n_blocks = math.prod(block_counts(grid))
        check_memory_bytes(INDEX_BYTES_PER_BLOCK * n_blocks, "world.resolution",
                           f"the block index of a {grid.shape[0]}x{grid.shape[1]}x{grid.shape[2]} voxel world "
                           f"({n_blocks:.3g} blocks of {BLOCK_EDGE}^3)")
    timings["load_s"] = time.perf_counter() - t0

    obstacles = obstacles_from_specs(spec.obstacles, grid, terrain, base_dir, scenario)
    infl = inflation_radius(vehicle_radius_m, safety_margin_m, grid, conservative)
    t_clear = float(vehicle_radius_m) + float(safety_margin_m)
    if dense:
        t0 = time.perf_counter()
        raw = _raw_dense(grid, obstacles, vmap, terrain)
        timings["rasterize_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        blocked = _dense_inflated(grid, obstacles, vmap, terrain, raw, infl, t_clear)
        timings["inflate_s"] = time.perf_counter() - t0
        occ = make_occupancy(grid, blocked)
        return World(grid, obstacles, occ, infl, vmap, terrain, timings, storage="dense",
                     terrain_clearance_m=t_clear, boundary_field=spec.boundary_field, _blocked=blocked,
                     _blocked_raw=raw)
    t0 = time.perf_counter()
    occ = build_block_occupancy(grid, obstacles, infl, terrain, t_clear)
    timings["inflate_s"] = time.perf_counter() - t0
    timings["stored_bytes"] = stored_bytes(occ)
    return World(grid, obstacles, occ, infl, vmap, terrain, timings, storage="sparse",
                 terrain_clearance_m=t_clear, boundary_field=spec.boundary_field)
