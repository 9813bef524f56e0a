"""The seabed as a world component: its voxel grid, occupancy with a safe altitude, distances, endpoints.

Conventions and the altitude guarantee: see :mod:`ftastar.world.terrain`.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError
from ..grid import VoxelGrid
from .projection import Bathymetry, fmt_region, load_bathymetry


# ========================================================================= terrain
class Terrain:
    """The seabed as a world component: occupancy, distances, endpoints, reports.

    (Drawing it is :func:`ftastar.viz.terrain_plot.plot_terrain_surface`.)

    Built by :func:`terrain_grid`.  ``kind = "terrain"``.  The grid spans the
    bathymetry's metric extent horizontally and, vertically, from one voxel below
    the deepest seabed (or ``-max_depth_m``) up to ``-min_depth_m`` (0 by default).
    """

    kind = "terrain"

    def __init__(self, bathy: Bathymetry, spec, dz: float):
        self.bathy = bathy
        self.spec = spec
        self.min_altitude_m = float(spec.min_altitude_m)
        self.min_depth_m = float(spec.min_depth_m or 0.0)
        self.max_depth_m = float(spec.max_depth_m) if spec.max_depth_m is not None else math.inf
        dx = float(bathy.x_m[1] - bathy.x_m[0])
        dy = float(bathy.y_m[1] - bathy.y_m[0])
        nx, ny = len(bathy.x_m) - 1, len(bathy.y_m) - 1
        self._fmax: tuple[np.ndarray, np.ndarray] | None = None
        M, land = self.footprint_max(bathy.x_m, bathy.y_m)
        self._fmax = (M, land)
        water = ~land
        if not water.any():
            raise InputError("world.terrain", f"the terrain {bathy.source.name!r} has no water in the region "
                                              f"(every column is land or coast)")
        # deepest reference seabed: the source nodes inside the world, and the metric nodes
        u, v = bathy.to_source(*np.meshgrid(bathy.x_m[[0, -1]], bathy.y_m[[0, -1]], indexing="ij"))
        src = bathy.source
        iu = (src.u >= u.min()) & (src.u <= u.max())
        iv = (src.v >= v.min()) & (src.v <= v.max())
        inner = src.values[np.ix_(iu, iv)]
        deepest = float(min(bathy.elevation_m.min(), inner.min() if inner.size else np.inf))
        z_top = -self.min_depth_m
        z_lo = deepest - dz
        if math.isfinite(self.max_depth_m):
            z_lo = max(z_lo, -self.max_depth_m)
        if z_lo >= z_top - 1e-9:
            raise InputError("world.terrain", f"no water column: the deepest seabed is {-deepest:.1f} m deep, "
                                              f"min_depth_m is {self.min_depth_m:g} m"
                                              + (f", max_depth_m is {self.max_depth_m:g} m"
                                                 if math.isfinite(self.max_depth_m) else ""))
        nz = int(math.ceil((z_top - z_lo) / dz - 1e-9))
        self.deepest_m = deepest
        self.grid = VoxelGrid(np.array([0.0, 0.0, z_top - nz * dz]), np.array([dx, dy, dz]), (nx, ny, nz))

    # ------------------------------------------------------------ elevation
    def seabed(self, x, y, exact: bool = False) -> np.ndarray:
        """Seabed elevation (metres): metric-grid bilinear, or the reference seabed if ``exact``."""
        return self.bathy.reference(x, y) if exact else self.bathy.seabed(x, y)

    def altitude(self, P, exact: bool = True) -> np.ndarray:
        """Height of points ``P`` (N, 3) above the seabed, metres (reference seabed by default)."""
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        return P[:, 2] - self.seabed(P[:, 0], P[:, 1], exact)

    def footprint_max(self, xe, ye):
        """See :meth:`Bathymetry.footprint_max`; cached for the terrain's own grid."""
        xe = np.asarray(xe, float)
        ye = np.asarray(ye, float)
        if (self._fmax is not None and len(xe) == len(self.bathy.x_m) and len(ye) == len(self.bathy.y_m)
                and np.allclose(xe, self.bathy.x_m, atol=1e-9) and np.allclose(ye, self.bathy.y_m, atol=1e-9)):
            return self._fmax
        return self.bathy.footprint_max(xe, ye)

    # ------------------------------------------------------------ occupancy
    def rasterize(self, grid: VoxelGrid, out: np.ndarray, clearance_m: float = 0.0, raw: bool | None = None,
                  max_block_voxels: int = 4_000_000) -> None:
        """Mark the voxels the seabed blocks in ``out`` (unpadded ``(nx, ny, nz)``, uint8 or bool).

        ``raw=True``: the seabed itself -- voxels whose centre is below the
        reference seabed at the column centre, and columns whose centre is on land.
        ``raw=False`` (the planners' occupancy): voxels whose bottom face is below
        ``max(seabed over the footprint) + min_altitude_m + clearance_m``, whose
        top face is above ``-min_depth_m`` or whose bottom face is below
        ``-max_depth_m``, and whole land columns.  ``raw=None`` means
        ``raw = (clearance_m == 0)``, matching ``build_world``'s two calls.
        Vectorised per column (numpy over x slabs).
        """
        if raw is None:
            raw = float(clearance_m) == 0.0
        nx, ny, nz = grid.shape
        dz = float(grid.resolution[2])
        zb = grid.origin[2] + np.arange(nz) * dz
        zt = zb + dz
        zc = zb + 0.5 * dz
        if raw:
            xc = grid.axis_centres(0)[:, None]
            yc = grid.axis_centres(1)[None, :]
            X, Y = np.broadcast_arrays(xc, yc)
            thr = self.bathy.reference(X, Y)
            land = self.bathy.land_at(X, Y)
            zcmp = zc
            zmask = np.zeros(nz, bool)
        else:
            xe = grid.origin[0] + np.arange(nx + 1) * grid.resolution[0]
            ye = grid.origin[1] + np.arange(ny + 1) * grid.resolution[1]
            M, land = self.footprint_max(xe, ye)
            thr = M + self.min_altitude_m + float(clearance_m)
            zcmp = zb
            tol = 1e-9 * dz
            zmask = (zt > -self.min_depth_m + tol) | (zb < -self.max_depth_m - tol)
        step = max(1, max_block_voxels // max(ny * nz, 1))
        for i0 in range(0, nx, step):
            i1 = min(i0 + step, nx)
            hit = (zcmp[None, None, :] < thr[i0:i1, :, None]) | land[i0:i1, :, None] | zmask[None, None, :]
            out[i0:i1] |= hit.astype(out.dtype)

    # ------------------------------------------------------------ distances
    def signed_distance(self, x, y, z, exact: bool = False) -> np.ndarray:
        """Approximate signed distance to the seabed surface, metres (negative below it).

        ``(z - s(x, y)) / sqrt(1 + |grad s|^2)``: the distance to the seabed's
        local tangent plane (exact for a planar seabed).  Broadcasts like the
        obstacle primitives; the seabed and its gradient are evaluated once on
        the broadcast ``(x, y)`` footprint (e.g. ``(n, m, 1)`` for grid blocks)
        and broadcast along ``z``.  ``exact`` uses the reference seabed height
        (the gradient is always the metric grid's).
        """
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        xb, yb = np.broadcast_arrays(x, y)
        s, gx, gy = self.bathy.seabed_and_gradient(xb, yb)
        if exact:
            s = self.bathy.reference(xb, yb)
        return (np.asarray(z, dtype=np.float64) - s) / np.sqrt(1.0 + gx * gx + gy * gy)

    def clearance(self, P) -> np.ndarray:
        """Signed distance of points ``P`` (N, 3) to the (reference) seabed."""
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        return self.signed_distance(P[:, 0], P[:, 1], P[:, 2], exact=True)

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """Box of the region below the highest seabed point (clipped to the grid)."""
        g = self.grid
        assert self._fmax is not None  # set in __init__
        top = min(float(self._fmax[0].max()), float(g.upper_m[2]))
        lo = g.origin.copy()
        hi = np.array([g.upper_m[0], g.upper_m[1], max(top, lo[2])])
        return lo, hi

    # ------------------------------------------------------------ endpoints
    def resolve_endpoints(self, scenario) -> tuple[np.ndarray, np.ndarray]:
        """Start and goal in metres from ``start``/``goal`` or ``start_latlon``/``goal_latlon``.

        Raises InputError for points outside the terrain, on land, under the
        seabed, closer to it than ``min_altitude_m`` or outside the depth bounds.
        """
        out = []
        for which in ("start", "goal"):
            p_m = getattr(scenario, which)
            p_ll = getattr(scenario, which + "_latlon")
            if p_m is not None and p_ll is not None:
                raise InputError(which, f"give either '{which}' (metres) or '{which}_latlon', not both")
            if p_m is not None:
                fld = which
                p = np.asarray(p_m, dtype=np.float64)
                where = f"({p[0]:g}, {p[1]:g}, {p[2]:g}) m"
            else:
                fld = which + "_latlon"
                lat, lon, depth = (float(v) for v in p_ll)
                x, y = self.bathy.from_latlon(lat, lon, fld)
                p = np.array([float(x), float(y), -depth])
                where = f"lat {lat:g}, lon {lon:g}"
            self._check_point(fld, p, where)
            out.append(p)
        return out[0], out[1]

    def _check_point(self, fld: str, p: np.ndarray, where: str) -> None:
        X, Y = self.bathy.extent_m
        if not (0.0 <= p[0] < X and 0.0 <= p[1] < Y):
            extra = ""
            if self.bathy.has_latlon and self.bathy.region is not None:
                extra = f" (region {fmt_region(self.bathy.region)})"
            raise InputError(fld, f"{where} lies outside the terrain, which spans x 0..{X:.0f} m, y 0..{Y:.0f} m{extra}")
        s = float(self.bathy.reference(p[0], p[1]))
        depth = -p[2]
        if bool(self.bathy.land_at(p[0], p[1])):
            what = f"the ground there is {s:+.1f} m" if s > 0 else "it is a coast or no-data cell of the bathymetry"
            raise InputError(fld, f"{where} is on land ({what}); choose a point over water")
        if p[2] < s:
            raise InputError(fld, f"{where} at depth {depth:g} m is under the seabed, which is {-s:.1f} m deep there")
        if p[2] - s < self.min_altitude_m:
            raise InputError(fld, f"{where} at depth {depth:g} m is only {p[2] - s:.1f} m above the seabed "
                                  f"({-s:.1f} m deep there); world.terrain.min_altitude_m requires {self.min_altitude_m:g} m, "
                                  f"so at most {-s - self.min_altitude_m:.1f} m deep")
        if depth < self.min_depth_m:
            raise InputError(fld, f"{where} at depth {depth:g} m is shallower than "
                                  f"world.terrain.min_depth_m = {self.min_depth_m:g} m")
        if depth > self.max_depth_m:
            raise InputError(fld, f"{where} at depth {depth:g} m is deeper than "
                                  f"world.terrain.max_depth_m = {self.max_depth_m:g} m")

    # ------------------------------------------------------------ reports
    def path_report(self, samples) -> dict:
        """Altitude and depth of a sampled path (reference seabed), plus lat/lon if geographic."""
        S = np.atleast_2d(np.asarray(samples, dtype=np.float64))
        if S.size == 0:
            return {"min_altitude_m": None, "max_depth_m": None, "min_depth_m": None}
        alt = self.altitude(S, exact=True)
        depth = -S[:, 2]
        rep = {
            "min_altitude_m": float(alt.min()),
            "max_depth_m": float(depth.max()),
            "min_depth_m": float(depth.min()),
            "terrain_source": self.bathy.source.name,
        }
        if self.bathy.has_latlon:
            lat, lon = self.bathy.to_latlon(S[:, 0], S[:, 1])
            rep["samples_latlon"] = np.column_stack([np.round(lat, 7), np.round(lon, 7), np.round(depth, 3)]).tolist()
        return rep


def terrain_grid(spec, base_dir: str | None = None, with_field: bool = True,
                 dense: bool = True) -> tuple[Terrain, VoxelGrid]:
    """The terrain and voxel grid of a :class:`~ftastar.world.scenario.WorldSpec` with ``terrain``.

    A world too large for the machine is refused (InputError naming ``world.resolution``
    with the estimate) before its columns are allocated; ``with_field`` counts a safety field,
    ``dense`` the voxels of a dense world (a sparse world pays for its columns only).
    """
    if spec.size is not None:
        raise InputError("world.size", "not used with a terrain: the terrain's region (or data extent) sets the world's "
                                       "extent and its depth range sets the height; remove 'size'")
    if any(float(o) != 0.0 for o in spec.origin):
        raise InputError("world.origin", "not used with a terrain: the local frame's origin is the terrain's "
                                         "south-west corner at the sea surface; remove 'origin'")
    dx, dy, dz = (float(r) for r in spec.resolution_xyz)
    bathy = load_bathymetry(spec.terrain, (dx, dy), base_dir, dz_m=dz if dense else None, with_field=with_field)
    terrain = Terrain(bathy, spec.terrain, dz)
    return terrain, terrain.grid
