"""From source grid to the local metric frame: cropping, the azimuthal-equidistant projection, resampling.

:func:`load_bathymetry` reads, crops, projects and resamples a terrain spec's
source to the voxel column corners of the world; :class:`Bathymetry` holds the
result with the reference seabed, land and the exact per-footprint maximum.
Conventions: see :mod:`ftastar.world.terrain`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ...errors import InputError
from ..grid import bytes_per_voxel, check_memory_bytes
from .readers import F_REGION, SourceGrid, read_source

#: Peak bytes per terrain column while resampling and taking footprint maxima (node arrays,
#: projected coordinates, interpolation temporaries; an upper estimate).
TERRAIN_BYTES_PER_COLUMN = 400


# ====================================================================== bathymetry
@njit(cache=True)
def bilinear_metric(E, dx, dy, x_max, y_max, x, y):
    """Bilinear value and gradient on the regular metric grid ``E`` (nodes at i*dx, j*dy), clamped.

    Compiled for the footprint maxima over every column; the arithmetic is the numpy
    expression's, term for term (no fast-math), so the values are the same.
    """
    nx = E.shape[0] - 1
    ny = E.shape[1] - 1
    n = x.shape[0]
    val = np.empty(n)
    gx = np.empty(n)
    gy = np.empty(n)
    for k in range(n):
        fx = min(max(x[k], 0.0), x_max) / dx
        fy = min(max(y[k], 0.0), y_max) / dy
        i = min(max(int(np.floor(fx)), 0), nx - 1)
        j = min(max(int(np.floor(fy)), 0), ny - 1)
        t = fx - i
        s = fy - j
        f00 = E[i, j]
        f10 = E[i + 1, j]
        f01 = E[i, j + 1]
        f11 = E[i + 1, j + 1]
        val[k] = (1 - t) * (1 - s) * f00 + t * (1 - s) * f10 + (1 - t) * s * f01 + t * s * f11
        gx[k] = ((1 - s) * (f10 - f00) + s * (f11 - f01)) / dx
        gy[k] = ((1 - t) * (f01 - f00) + t * (f11 - f10)) / dy
    return val, gx, gy


def _bilinear_rect(u: np.ndarray, v: np.ndarray, F: np.ndarray, qu, qv) -> np.ndarray:
    """Bilinear interpolation on a rectilinear grid (queries clamped to the grid)."""
    qu = np.clip(qu, u[0], u[-1])
    qv = np.clip(qv, v[0], v[-1])
    i = np.clip(np.searchsorted(u, qu, side="right") - 1, 0, len(u) - 2)
    j = np.clip(np.searchsorted(v, qv, side="right") - 1, 0, len(v) - 2)
    t = (qu - u[i]) / (u[i + 1] - u[i])
    s = (qv - v[j]) / (v[j + 1] - v[j])
    return ((1 - t) * (1 - s) * F[i, j] + t * (1 - s) * F[i + 1, j]
            + (1 - t) * s * F[i, j + 1] + t * s * F[i + 1, j + 1])


@dataclass
class Bathymetry:
    """Seabed elevation on the world's metric grid, with its reference source.

    Attributes
    ----------
    x_m, y_m : (nx + 1,), (ny + 1,) float
        Node coordinates (ascending, metres, local frame): the voxel column corners.
    elevation_m : (nx + 1, ny + 1) float64
        Reference seabed at the nodes (metres, up positive).
    land_mask : (nx + 1, ny + 1) bool
        Nodes on land (see module docs).
    source : SourceGrid
        The (cropped) source data; its ``values`` are the reference seabed nodes
        (fill and no-data set to 0).
    src_land : bool array like ``source.values``
    crs : str or pyproj CRS or None
        The projected CRS of the local frame before the offset (``None`` for plain metric data).
    offset_m : (2,) float
        ``local = projected - offset_m``.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    elevation_m: np.ndarray
    land_mask: np.ndarray
    source: SourceGrid
    src_land: np.ndarray
    crs: object | None
    offset_m: np.ndarray
    region: tuple | None = None
    n_fill: int = 0
    _to_ll: object | None = field(default=None, repr=False)
    _from_ll: object | None = field(default=None, repr=False)
    _node_uv: tuple | None = field(default=None, repr=False)

    # ------------------------------------------------------------ projection
    @property
    def has_latlon(self) -> bool:
        return self.crs is not None

    @property
    def extent_m(self) -> tuple[float, float]:
        return float(self.x_m[-1]), float(self.y_m[-1])

    def _transformers(self):
        if self._to_ll is None:
            from pyproj import Transformer

            self._to_ll = Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True)
            self._from_ll = Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        return self._to_ll, self._from_ll

    def _need_latlon(self, field_: str):
        if not self.has_latlon:
            raise InputError(field_, f"the terrain {self.source.name!r} has no geographic reference "
                                     f"(plain metric data); give positions in metres")

    def to_latlon(self, x, y, field_: str = "world.terrain") -> tuple[np.ndarray, np.ndarray]:
        """Local metres -> (latitude, longitude) degrees."""
        self._need_latlon(field_)
        to_ll, _ = self._transformers()
        lon, lat = to_ll.transform(np.asarray(x, float) + self.offset_m[0], np.asarray(y, float) + self.offset_m[1])
        return np.asarray(lat), np.asarray(lon)

    def from_latlon(self, lat, lon, field_: str = "world.terrain") -> tuple[np.ndarray, np.ndarray]:
        """(latitude, longitude) degrees -> local metres."""
        self._need_latlon(field_)
        _, from_ll = self._transformers()
        X, Y = from_ll.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.asarray(X) - self.offset_m[0], np.asarray(Y) - self.offset_m[1]

    def to_source(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Local metres -> the source's own coordinates (lon/lat degrees, or metres)."""
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if self.source.geographic:
            lat, lon = self.to_latlon(x, y)
            if self.source.u[-1] > 180.0:
                lon = np.mod(lon, 360.0)
            return lon, lat
        return x + self.offset_m[0], y + self.offset_m[1]

    # ------------------------------------------------------------ elevation
    def reference(self, x, y) -> np.ndarray:
        """The reference seabed (source data, bilinear in source coordinates) at local points."""
        u, v = self.to_source(x, y)
        return _bilinear_rect(self.source.u, self.source.v, self.source.values, u, v)

    def land_at(self, x, y) -> np.ndarray:
        """True where the nearest source node is land/fill or the reference seabed is >= 0."""
        u, v = self.to_source(x, y)
        return self._land_uv(u, v) | (_bilinear_rect(self.source.u, self.source.v, self.source.values, u, v) >= 0.0)

    def _land_uv(self, u, v) -> np.ndarray:
        su, sv = self.source.u, self.source.v
        i = np.clip(np.searchsorted(0.5 * (su[1:] + su[:-1]), u), 0, len(su) - 1)
        j = np.clip(np.searchsorted(0.5 * (sv[1:] + sv[:-1]), v), 0, len(sv) - 1)
        return self.src_land[i, j]

    def seabed(self, x, y) -> np.ndarray:
        """Bilinear elevation of the metric grid (clamped to its extent)."""
        return self.seabed_and_gradient(x, y)[0]

    def seabed_and_gradient(self, x, y):
        """Metric-grid bilinear elevation and its gradient ``(s, ds/dx, ds/dy)``."""
        xb, yb = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        dx = float(self.x_m[1] - self.x_m[0])
        dy = float(self.y_m[1] - self.y_m[0])
        E = np.ascontiguousarray(self.elevation_m, dtype=np.float64)
        val, gx, gy = bilinear_metric(E, dx, dy, float(self.x_m[-1]), float(self.y_m[-1]),
                                       np.ascontiguousarray(xb).ravel(), np.ascontiguousarray(yb).ravel())
        return val.reshape(xb.shape), gx.reshape(xb.shape), gy.reshape(xb.shape)

    # ------------------------------------------------------------ footprints
    def footprint_max(self, xe: np.ndarray, ye: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact maximum of the reference seabed over each column footprint, and land columns.

        ``xe`` (nx + 1,), ``ye`` (ny + 1,) are the column edges (metres); column
        ``(i, j)`` is ``[xe[i], xe[i+1]] x [ye[j], ye[j+1]]``.  The maximum of a
        piecewise-bilinear surface over an axis-aligned box of its source
        coordinates is attained at a point ``(u*, v*)`` with each coordinate a box
        edge or a source node inside the box, so those candidates are evaluated
        (a vectorised loop over candidate ranks).  For geographic data the box is
        the longitude/latitude bounding box of the footprint's corners.  Returns
        ``(M, land)`` of shape ``(nx, ny)``; ``land`` is True where the footprint
        reaches sea level or its corners or centre are on land.
        """
        xe = np.asarray(xe, dtype=np.float64)
        ye = np.asarray(ye, dtype=np.float64)
        src = self.source
        XE, YE = np.meshgrid(xe, ye, indexing="ij")
        if (self._node_uv is not None and xe.shape == self.x_m.shape and ye.shape == self.y_m.shape
                and np.array_equal(xe, self.x_m) and np.array_equal(ye, self.y_m)):
            U, V = self._node_uv
        else:
            U, V = self.to_source(XE, YE)  # footprint corners in source coordinates
        xc = 0.5 * (xe[:-1] + xe[1:])
        yc = 0.5 * (ye[:-1] + ye[1:])
        UC, VC = self.to_source(*np.meshgrid(xc, yc, indexing="ij"))
        if src.geographic:
            c4u = (U[:-1, :-1], U[1:, :-1], U[:-1, 1:], U[1:, 1:])
            c4v = (V[:-1, :-1], V[1:, :-1], V[:-1, 1:], V[1:, 1:])
            u0, u1 = np.minimum.reduce(c4u), np.maximum.reduce(c4u)
            v0, v1 = np.minimum.reduce(c4v), np.maximum.reduce(c4v)
        else:  # axis-aligned: separable boxes
            ue = xe + self.offset_m[0]
            vee = ye + self.offset_m[1]
            u0, u1 = ue[:-1, None], ue[1:, None]
            v0, v1 = vee[None, :-1], vee[None, 1:]
        shape = (len(xe) - 1, len(ye) - 1)
        M = np.full(shape, -np.inf)
        for cu in _candidates(src.u, u0, u1):
            for cv in _candidates(src.v, v0, v1):
                np.maximum(M, _bilinear_rect(src.u, src.v, src.values, cu, cv), out=M)
        # the metric grid's bilinear surface at the corners and centre (equal to the
        # reference at the corners when the edges are the grid's nodes)
        corners = ((slice(None, -1), slice(None, -1)), (slice(1, None), slice(None, -1)),
                   (slice(None, -1), slice(1, None)), (slice(1, None), slice(1, None)))
        for si, sj in corners:
            np.maximum(M, self.seabed(XE[si, sj], YE[si, sj]), out=M)
        np.maximum(M, self.seabed(xc[:, None], yc[None, :]), out=M)
        land = (M >= 0.0) | self._land_uv(UC, VC)
        for si, sj in corners:
            land |= self._land_uv(U[si, sj], V[si, sj])
        return M, land


def _candidates(nodes: np.ndarray, lo, hi) -> list:
    """Per-box candidate coordinates: both edges and every node strictly inside."""
    lo_i = np.searchsorted(nodes, lo, side="right")
    hi_i = np.searchsorted(nodes, hi, side="left")
    cnt = np.maximum(hi_i - lo_i, 0)
    out = [lo, hi]
    kmax = int(cnt.max()) if np.size(cnt) else 0
    for r in range(kmax):
        idx = np.clip(lo_i + r, 0, len(nodes) - 1)
        out.append(np.where(r < cnt, nodes[idx], lo))
    return out


def _inscribed_rect(fwd, region, n: int = 257):
    """Largest axis-aligned projected rectangle inside a lon/lat box (projection ``fwd``)."""
    lon0, lon1, lat0, lat1 = region
    lats = np.linspace(lat0, lat1, n)
    lons = np.linspace(lon0, lon1, n)
    xw, _ = fwd.transform(np.full(n, lon0), lats)
    xe, _ = fwd.transform(np.full(n, lon1), lats)
    _, ys = fwd.transform(lons, np.full(n, lat0))
    _, yn = fwd.transform(lons, np.full(n, lat1))
    return float(np.max(xw)), float(np.min(xe)), float(np.max(ys)), float(np.min(yn))


def fmt_region(r) -> str:
    return f"lon {r[0]:g}..{r[1]:g}, lat {r[2]:g}..{r[3]:g}"


def _crop(src: SourceGrid, ulo: float, uhi: float, vlo: float, vhi: float) -> SourceGrid:
    """Source nodes covering ``[ulo, uhi] x [vlo, vhi]`` (one node beyond each side)."""
    i0 = max(int(np.searchsorted(src.u, ulo, side="right")) - 1, 0)
    i1 = min(int(np.searchsorted(src.u, uhi, side="left")) + 1, len(src.u))
    j0 = max(int(np.searchsorted(src.v, vlo, side="right")) - 1, 0)
    j1 = min(int(np.searchsorted(src.v, vhi, side="left")) + 1, len(src.v))
    i1, j1 = max(i1, i0 + 2), max(j1, j0 + 2)
    return SourceGrid(src.u[i0:i1].copy(), src.v[j0:j1].copy(), src.values[i0:i1, j0:j1].copy(),
                      src.geographic, src.name, src.crs, src.fill_value)


def _coverage(src: SourceGrid) -> str:
    if src.geographic:
        return f"lon {src.u[0]:.4f}..{src.u[-1]:.4f}, lat {src.v[0]:.4f}..{src.v[-1]:.4f}"
    return f"x {src.u[0]:.1f}..{src.u[-1]:.1f} m, y {src.v[0]:.1f}..{src.v[-1]:.1f} m"


def aeqd_crs(lat0: float, lon0: float) -> str:
    """The local projection used for geographic data (documented in docs/terrain.md)."""
    return f"+proj=aeqd +lat_0={lat0:.10g} +lon_0={lon0:.10g} +datum=WGS84 +units=m +no_defs"


def estimate_terrain_bytes(nx: float, ny: float, nz: float = 0.0, with_field: bool = True) -> float:
    """Bytes a terrain world of ``nx`` x ``ny`` columns and ``nz`` layers needs (an upper estimate).

    The resampling and the footprint maxima hold about :data:`TERRAIN_BYTES_PER_COLUMN`
    bytes per column at their peak; the voxel world needs
    :func:`~ftastar.world.grid.bytes_per_voxel` per padded voxel.
    """
    columns = (float(nx) + 1.0) * (float(ny) + 1.0)
    voxels = (float(nx) + 2.0) * (float(ny) + 2.0) * (float(nz) + 2.0) if nz > 0 else 0.0
    return columns * TERRAIN_BYTES_PER_COLUMN + voxels * bytes_per_voxel(with_field)


def _check_terrain_memory(spec, X: float, Y: float, dx: float, dy: float, deepest_m: float, dz_m: float | None,
                          with_field: bool) -> None:
    """Refuse a terrain world too large for the machine before any per-column array is allocated."""
    nx, ny = math.floor(X / dx + 1e-9), math.floor(Y / dy + 1e-9)
    nz = 0.0
    what = f"a terrain of {nx:.0f} x {ny:.0f} columns"
    if dz_m is not None and dz_m > 0:
        z_top = -float(spec.min_depth_m or 0.0)
        z_lo = deepest_m - dz_m
        if spec.max_depth_m is not None:
            z_lo = max(z_lo, -float(spec.max_depth_m))
        nz = max(math.ceil((z_top - z_lo) / dz_m - 1e-9), 1)
        what = f"a {nx:.0f}x{ny:.0f}x{nz:.0f} voxel terrain world"
    check_memory_bytes(estimate_terrain_bytes(nx, ny, nz, with_field), "world.resolution", what)


def load_bathymetry(spec, resolution_xy, base_dir: str | None = None, src: SourceGrid | None = None,
                    dz_m: float | None = None, with_field: bool = True) -> Bathymetry:
    """Read, crop, project and resample the bathymetry of a terrain spec.

    ``resolution_xy`` is the world's ``(dx, dy)``; the result's nodes are the
    voxel column corners of a grid of whole voxels inside the data (and region).
    Before the columns are allocated the memory the world will need is estimated
    (with the vertical resolution ``dz_m``, when given, and a safety field when
    ``with_field``) and a world too large for the machine is refused with an
    InputError naming ``world.resolution`` and the estimate.
    """
    from pyproj import Transformer
    from scipy.interpolate import RegularGridInterpolator

    dx, dy = (float(r) for r in resolution_xy)
    src = read_source(spec, base_dir) if src is None else src
    # ---- land handling on the source nodes: fill and no-data become sea level (land)
    vals = src.values
    nodata = ~np.isfinite(vals)
    fill = np.zeros_like(nodata) if src.fill_value is None else (vals == src.fill_value)
    fill &= ~nodata
    n_fill = int(fill.sum())
    ref = np.where(nodata | fill, 0.0, vals)  # land is then exactly `ref >= 0`
    src = SourceGrid(src.u, src.v, ref, src.geographic, src.name, src.crs, src.fill_value)
    region = tuple(float(r) for r in spec.region) if spec.region is not None else None

    # ---- the local frame: rectangle [X0, X1] x [Y0, Y1] of projected metres
    if src.geographic:
        if region is None:
            region = (float(src.u[0]), float(src.u[-1]), float(src.v[0]), float(src.v[-1]))
        rs = list(region)
        if src.u[-1] > 180.0 and rs[0] < 0:  # 0..360 data: the region in the same convention
            rs[0], rs[1] = rs[0] % 360.0, rs[1] % 360.0
        if not (rs[0] >= src.u[0] and rs[1] <= src.u[-1] and rs[2] >= src.v[0] and rs[3] <= src.v[-1]):
            raise InputError(F_REGION, f"region {fmt_region(region)} is not inside the coverage of "
                                        f"{src.name}: {_coverage(src)}")
        lat_c = 0.5 * (rs[2] + rs[3])
        lon_c = ((0.5 * (rs[0] + rs[1]) + 180.0) % 360.0) - 180.0
        crs: object | None = aeqd_crs(lat_c, lon_c)
        fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        X0, X1, Y0, Y1 = _inscribed_rect(fwd, tuple(rs))
        src = _crop(src, *rs)
    elif src.crs is not None:  # projected GeoTIFF
        crs = src.crs
        if region is not None:
            fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
            X0, X1, Y0, Y1 = _inscribed_rect(fwd, region)
            if not (src.u[0] <= X0 and src.u[-1] >= X1 and src.v[0] <= Y0 and src.v[-1] >= Y1):
                raise InputError(F_REGION, f"region {fmt_region(region)} is not inside the coverage of "
                                            f"{src.name}: {_coverage(src)} in its CRS")
            src = _crop(src, X0, X1, Y0, Y1)
        else:
            X0, X1, Y0, Y1 = float(src.u[0]), float(src.u[-1]), float(src.v[0]), float(src.v[-1])
    else:
        if region is not None:
            raise InputError(F_REGION, f"{src.name} is plain metric data without a geographic reference; "
                                        f"a lon/lat region cannot crop it (remove 'region')")
        crs = None
        X0, X1, Y0, Y1 = float(src.u[0]), float(src.u[-1]), float(src.v[0]), float(src.v[-1])

    _check_terrain_memory(spec, X1 - X0, Y1 - Y0, dx, dy, float(np.min(src.values)), dz_m, with_field)
    nx = int(math.floor((X1 - X0) / dx + 1e-9))
    ny = int(math.floor((Y1 - Y0) / dy + 1e-9))
    if nx < 1 or ny < 1:
        raise InputError("world.resolution", f"the terrain covers only {X1 - X0:.0f} x {Y1 - Y0:.0f} m, less than "
                                             f"one voxel column of {dx:g} x {dy:g} m")
    x_m = np.arange(nx + 1) * dx
    y_m = np.arange(ny + 1) * dy
    bathy = Bathymetry(x_m, y_m, np.empty((nx + 1, ny + 1)), np.empty((nx + 1, ny + 1), bool), src,
                       src.values >= 0.0, crs, np.array([X0, Y0]), region, n_fill)
    XN, YN = np.meshgrid(x_m, y_m, indexing="ij")
    U, V = bathy.to_source(XN, YN)
    rgi = RegularGridInterpolator((src.u, src.v), src.values, method="linear")
    pts = np.stack([np.clip(U, src.u[0], src.u[-1]).ravel(), np.clip(V, src.v[0], src.v[-1]).ravel()], axis=-1)
    bathy.elevation_m = rgi(pts).reshape(U.shape)
    bathy.land_mask = bathy._land_uv(U, V) | (bathy.elevation_m >= 0.0)
    bathy._node_uv = (U, V)
    return bathy
