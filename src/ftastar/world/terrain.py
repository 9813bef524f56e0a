"""Real seabed terrain: bathymetry loaders, a local metric frame, occupancy with a safe altitude.

Conventions (see ``docs/terrain.md``)
-------------------------------------
* World ``z`` is *elevation* in metres: up positive, ``0`` is the sea surface,
  the seabed is negative; depth is ``-z``.
* Horizontal ``x`` is east and ``y`` north, metres, in a local metric frame whose
  origin is the south-west corner of the world (the region's south-west corner,
  up to the inscribed-rectangle trim described below).
* Arrays over the metric grid are indexed ``[i, j]`` = ``(x, y)`` like the voxel
  grid; 2-D arrays *in files* are ``(rows = y / latitude, columns = x /
  longitude)`` like GEBCO and matplotlib's ``topobathy`` sample.

The *reference seabed* is the source data interpolated bilinearly in the
source's own coordinates (longitude/latitude for geographic data, metres
otherwise), after the land handling below.  Geographic data are mapped to metres
with an azimuthal-equidistant projection centred on the region
(``+proj=aeqd +lat_0=<centre lat> +lon_0=<centre lon> +datum=WGS84``); the world
is the largest axis-aligned rectangle of that projection that lies inside the
region, trimmed to whole voxels, and ``offset_m`` is that rectangle's
south-west corner in projected metres (``local = projected - offset_m``).

The reference seabed is resampled (scipy ``RegularGridInterpolator``, linear) to
the world's horizontal resolution at the voxel *column corners*
(:attr:`Bathymetry.x_m`, :attr:`Bathymetry.y_m`); :meth:`Bathymetry.seabed`
interpolates that metric grid bilinearly (fast; used for the distance field),
:meth:`Bathymetry.reference` evaluates the reference seabed itself (used for
occupancy, endpoint checks and reports).

Land: source nodes that are NaN/no-data, equal to the *fill value*
(``land_value``; matplotlib's ``topobathy`` uses ``-1`` along the coast) or at
or above sea level are land.  Fill and no-data nodes take elevation 0 (sea
level) in the reference seabed, real land keeps its (positive) height, so the
reference seabed is never below the raw data.  A point is *on land* when its
nearest source node is land or the reference seabed there is at or above 0.

Altitude guarantee: the planners' occupancy blocks a voxel when its bottom face
is below ``max(seabed over its footprint) + min_altitude_m + clearance_m``, where
the maximum of the (piecewise-bilinear) reference seabed over the footprint is
computed exactly (footprint corners, source nodes inside and crossings of the
footprint's edges with the source grid lines; for geographic data over the
footprint's longitude/latitude bounding box, which contains it).  So every point
of every free voxel is at least ``min_altitude_m + clearance_m`` above the
seabed, and a path through free voxels (no corner cutting) is too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from .grid import VoxelGrid

#: Fill value of matplotlib's ``topobathy.npz`` sample (coast cells without data).
TOPOBATHY_FILL = -1.0
#: Name of the bundled sample source.
TOPOBATHY = "topobathy"

_F_SRC = "world.terrain.source"
_F_REGION = "world.terrain.region"
_F_VAR = "world.terrain.variable"
_F_CELL = "world.terrain.cell_size_m"

_LON_NAMES = ("lon", "longitude", "x")
_LAT_NAMES = ("lat", "latitude", "y")
_ELEV_NAMES = ("elevation", "z")


# ====================================================================== source grid
@dataclass
class SourceGrid:
    """Bathymetry as read from a source, before projection.

    ``u``/``v`` are strictly ascending node coordinates (longitude/latitude in
    degrees when ``geographic``, else metres); ``values`` is ``(len(u), len(v))``
    elevation (metres, NaN = no data) indexed ``[u, v]``.
    """

    u: np.ndarray
    v: np.ndarray
    values: np.ndarray
    geographic: bool
    name: str
    crs: object | None = None  # pyproj-compatible CRS of a projected source (metres)
    fill_value: float | None = None


def _axis(a, name: str, field_: str) -> tuple[np.ndarray, bool]:
    """A validated 1-D coordinate array; returns it ascending and whether it was flipped."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 1 or len(a) < 2:
        raise InputError(field_, f"coordinate '{name}' must be a 1-D array of at least 2 values (got shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise InputError(field_, f"coordinate '{name}' has non-finite values")
    d = np.diff(a)
    if np.all(d > 0):
        return a, False
    if np.all(d < 0):
        return a[::-1].copy(), True
    raise InputError(field_, f"coordinate '{name}' is not strictly monotonic (it must increase or decrease throughout)")


def _from_rows(elev_rows, x, y, xname: str, yname: str, geographic: bool, name: str, field_: str = _F_SRC,
               crs=None) -> SourceGrid:
    """A :class:`SourceGrid` from a ``(rows = y, columns = x)`` array and its coordinates."""
    e = np.asarray(elev_rows, dtype=np.float64)
    if e.ndim != 2:
        raise InputError(field_, f"elevation must be a 2-D array (got shape {e.shape})")
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 1 or y.ndim != 1 or e.shape != (len(y), len(x)):
        raise InputError(
            field_,
            f"coordinate arrays do not match the elevation grid: elevation has shape {e.shape} "
            f"(rows = {yname}, columns = {xname}) but len({yname}) = {y.size} and len({xname}) = {x.size}; "
            f"expected shape (len({yname}), len({xname})) = ({y.size}, {x.size})"
            + ("; transpose an array indexed [x, y]" if e.shape == (len(x), len(y)) else ""),
        )
    x, fx = _axis(x, xname, field_)
    y, fy = _axis(y, yname, field_)
    vals = e.T  # [x, y]
    if fx:
        vals = vals[::-1, :]
    if fy:
        vals = vals[:, ::-1]
    return SourceGrid(x, y, np.ascontiguousarray(vals), geographic, name, crs)


# -------------------------------------------------------------------------- readers
def read_topobathy() -> SourceGrid:
    """matplotlib's bundled ``topobathy.npz`` (``topo`` (lat, lon) metres, longitude in degrees east)."""
    from matplotlib import cbook

    d = cbook.get_sample_data("topobathy.npz")
    lon = np.asarray(d["longitude"], dtype=np.float64)
    lat = np.asarray(d["latitude"], dtype=np.float64)
    src = _from_rows(d["topo"], lon, lat, "longitude", "latitude", True, TOPOBATHY)
    src.fill_value = TOPOBATHY_FILL
    return src


def _is_degrees(var, values) -> bool:
    units = str(getattr(var, "attrs", {}).get("units", "")).lower()
    if "degree" in units or units in ("deg", "degrees_east", "degrees_north"):
        return True
    if units in ("m", "metre", "meter", "metres", "meters", "km"):
        return False
    return bool(np.nanmax(np.abs(values)) <= 360.0)


def read_netcdf(path: Path, variable: str | None = None) -> SourceGrid:
    """A GEBCO-style netCDF grid: ``lat``/``lon`` (or ``latitude``/``longitude``, ``y``/``x``)
    coordinates and an ``elevation`` (or ``z``, or ``variable``) variable."""
    import xarray as xr

    ds, errors = None, []
    for engine in ("h5netcdf", "netcdf4", "scipy"):
        try:
            ds = xr.open_dataset(path, engine=engine)
            break
        except Exception as err:
            errors.append(f"{engine}: {err}")
    if ds is None:
        raise InputError(_F_SRC, f"cannot read {path} as netCDF ({'; '.join(errors)})")
    with ds:
        names = list(ds.variables)

        def find(cands, what):
            for c in cands:
                if c in ds.variables and ds[c].ndim == 1:
                    return c
            raise InputError(_F_SRC, f"{path.name}: no {what} coordinate (looked for {', '.join(cands)}); "
                                     f"variables found: {', '.join(names) or 'none'}")

        xname = find(_LON_NAMES, "longitude/x")
        yname = find(_LAT_NAMES, "latitude/y")
        if variable is not None:
            if variable not in ds.data_vars:
                raise InputError(_F_VAR, f"{path.name} has no variable {variable!r}; variables found: {', '.join(names)}")
            vname = variable
        else:
            vname = next((c for c in _ELEV_NAMES if c in ds.data_vars), None)
            if vname is None:
                raise InputError(
                    _F_VAR,
                    f"{path.name} has no elevation variable (looked for {', '.join(_ELEV_NAMES)}); "
                    f"variables found: {', '.join(names)}; name the elevation with world.terrain.variable",
                )
        da = ds[vname]
        da = da.squeeze(drop=True) if da.ndim > 2 else da
        xdim, ydim = ds[xname].dims[0], ds[yname].dims[0]
        if set(da.dims) != {xdim, ydim}:
            raise InputError(
                _F_SRC,
                f"{path.name}: variable {vname!r} has dimensions {da.dims} and shape {da.shape}, which do not "
                f"match the coordinates {yname!r} ({ydim}, {ds[yname].size}) and {xname!r} ({xdim}, {ds[xname].size})",
            )
        x = ds[xname].values
        y = ds[yname].values
        geo_x, geo_y = _is_degrees(ds[xname], x), _is_degrees(ds[yname], y)
        if geo_x != geo_y:
            raise InputError(_F_SRC, f"{path.name}: {xname!r} and {yname!r} are in different units")
        rows = np.asarray(da.transpose(ydim, xdim).values, dtype=np.float64)
    xn = "longitude" if geo_x else "x"
    yn = "latitude" if geo_y else "y"
    return _from_rows(rows, x, y, xn, yn, geo_x, path.name)


def read_geotiff(path: Path) -> SourceGrid:
    """A GeoTIFF DEM (band 1): geographic CRS -> longitude/latitude, projected CRS in metres."""
    import rasterio

    try:
        src = rasterio.open(path)
    except Exception as err:
        raise InputError(_F_SRC, f"cannot read {path} as GeoTIFF ({err})") from None
    with src:
        T = src.transform
        if T.b != 0 or T.d != 0:
            raise InputError(_F_SRC, f"{path.name}: rotated or sheared rasters are not supported (transform {tuple(T)[:6]})")
        if src.crs is None:
            raise InputError(_F_SRC, f"{path.name} has no CRS; give a geographic (e.g. EPSG:4326) or metric projected CRS")
        band = src.read(1, masked=True).astype(np.float64).filled(np.nan)
        crs = src.crs
        x = T.c + (np.arange(src.width) + 0.5) * T.a
        y = T.f + (np.arange(src.height) + 0.5) * T.e
    from pyproj import CRS

    pcrs = CRS.from_user_input(crs.to_wkt())
    if pcrs.is_geographic:
        return _from_rows(band, x, y, "longitude", "latitude", True, path.name)
    unit = pcrs.axis_info[0].unit_conversion_factor if pcrs.axis_info else 1.0
    if abs(unit - 1.0) > 1e-12:
        raise InputError(_F_SRC, f"{path.name}: projected CRS units must be metres (got a factor {unit} m per unit)")
    return _from_rows(band, x, y, "x", "y", False, path.name, crs=pcrs)


def read_numpy(path: Path, cell_size_m: float | None) -> SourceGrid:
    """``.npz`` with ``elevation`` (rows = y) and optional ``x_m``/``y_m`` or ``lat``/``lon``;
    ``.npy``: a plain elevation array (row 0 south, column 0 west) with ``cell_size_m``."""
    try:
        data = np.load(path, allow_pickle=False)
    except Exception as err:
        raise InputError(_F_SRC, f"cannot read {path}: {err}") from None
    if isinstance(data, np.ndarray):
        keys, elev = {}, data
    else:
        with data:
            keys = {k: np.asarray(data[k]) for k in data.files}
        if "elevation" not in keys:
            raise InputError(_F_SRC, f"{path.name} has no 'elevation' array; arrays found: {', '.join(keys) or 'none'}")
        elev = keys["elevation"]
    if elev.ndim != 2:
        raise InputError(_F_SRC, f"{path.name}: elevation must be a 2-D array (got shape {elev.shape})")
    lat = keys.get("lat", keys.get("latitude"))
    lon = keys.get("lon", keys.get("longitude"))
    if "x_m" in keys or "y_m" in keys:
        if "x_m" not in keys or "y_m" not in keys:
            raise InputError(_F_SRC, f"{path.name}: give both 'x_m' and 'y_m'")
        return _from_rows(elev, keys["x_m"], keys["y_m"], "x_m", "y_m", False, path.name)
    if lat is not None or lon is not None:
        if lat is None or lon is None:
            raise InputError(_F_SRC, f"{path.name}: give both 'lat' and 'lon'")
        return _from_rows(elev, lon, lat, "lon", "lat", True, path.name)
    if cell_size_m is None:
        raise InputError(_F_CELL, f"{path.name} has no coordinates: give world.terrain.cell_size_m (metres between samples)")
    ny, nx = elev.shape
    return _from_rows(elev, np.arange(nx) * cell_size_m, np.arange(ny) * cell_size_m, "x", "y", False, path.name)


def read_source(spec, base_dir: str | None = None) -> SourceGrid:
    """Read the bathymetry a :class:`~ftastar.world.scenario.TerrainSpec` names."""
    source = str(spec.source)
    if source.lower() == TOPOBATHY:
        src = read_topobathy()
    else:
        path = Path(source).expanduser()
        if not path.is_absolute() and base_dir is not None and not path.exists():
            path = Path(base_dir) / path
        if not path.is_file():
            raise InputError(_F_SRC, f"{source!r} is not a file; give '{TOPOBATHY}' (matplotlib's sample) or a "
                                     f".nc, .tif/.tiff, .npz or .npy file")
        ext = path.suffix.lower()
        if ext in (".nc", ".nc4", ".netcdf", ".grd"):
            src = read_netcdf(path, spec.variable)
        elif ext in (".tif", ".tiff"):
            src = read_geotiff(path)
        elif ext in (".npz", ".npy"):
            src = read_numpy(path, spec.cell_size_m)
        else:
            raise InputError(_F_SRC, f"unknown bathymetry format {ext!r} ({path.name}); allowed: .nc, .tif, .tiff, .npz, .npy")
    if spec.land_value is not None:
        src.fill_value = float(spec.land_value)
    if src.geographic:
        _normalise_lon(src)
    return src


def _normalise_lon(src: SourceGrid) -> None:
    """Longitudes to -180..180 when that keeps them ascending (0..360 data otherwise stay)."""
    if src.u[-1] > 180.0 and src.u[0] >= 180.0:
        src.u = src.u - 360.0


# ====================================================================== bathymetry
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
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        dx = self.x_m[1] - self.x_m[0]
        dy = self.y_m[1] - self.y_m[0]
        nx, ny = len(self.x_m) - 1, len(self.y_m) - 1
        fx = np.clip(x, 0.0, self.x_m[-1]) / dx
        fy = np.clip(y, 0.0, self.y_m[-1]) / dy
        i = np.clip(np.floor(fx).astype(np.int64), 0, nx - 1)
        j = np.clip(np.floor(fy).astype(np.int64), 0, ny - 1)
        t = fx - i
        s = fy - j
        E = self.elevation_m
        f00, f10, f01, f11 = E[i, j], E[i + 1, j], E[i, j + 1], E[i + 1, j + 1]
        val = (1 - t) * (1 - s) * f00 + t * (1 - s) * f10 + (1 - t) * s * f01 + t * s * f11
        gx = ((1 - s) * (f10 - f00) + s * (f11 - f01)) / dx
        gy = ((1 - t) * (f01 - f00) + t * (f11 - f10)) / dy
        return val, gx, gy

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


def _fmt_region(r) -> str:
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


def load_bathymetry(spec, resolution_xy, base_dir: str | None = None, src: SourceGrid | None = None) -> Bathymetry:
    """Read, crop, project and resample the bathymetry of a terrain spec.

    ``resolution_xy`` is the world's ``(dx, dy)``; the result's nodes are the
    voxel column corners of a grid of whole voxels inside the data (and region).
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
            raise InputError(_F_REGION, f"region {_fmt_region(region)} is not inside the coverage of "
                                        f"{src.name}: {_coverage(src)}")
        lat_c = 0.5 * (rs[2] + rs[3])
        lon_c = ((0.5 * (rs[0] + rs[1]) + 180.0) % 360.0) - 180.0
        crs = aeqd_crs(lat_c, lon_c)
        fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        X0, X1, Y0, Y1 = _inscribed_rect(fwd, tuple(rs))
        src = _crop(src, *rs)
    elif src.crs is not None:  # projected GeoTIFF
        crs = src.crs
        if region is not None:
            fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
            X0, X1, Y0, Y1 = _inscribed_rect(fwd, region)
            if not (src.u[0] <= X0 and src.u[-1] >= X1 and src.v[0] <= Y0 and src.v[-1] >= Y1):
                raise InputError(_F_REGION, f"region {_fmt_region(region)} is not inside the coverage of "
                                            f"{src.name}: {_coverage(src)} in its CRS")
            src = _crop(src, X0, X1, Y0, Y1)
        else:
            X0, X1, Y0, Y1 = float(src.u[0]), float(src.u[-1]), float(src.v[0]), float(src.v[-1])
    else:
        if region is not None:
            raise InputError(_F_REGION, f"{src.name} is plain metric data without a geographic reference; "
                                        f"a lon/lat region cannot crop it (remove 'region')")
        crs = None
        X0, X1, Y0, Y1 = float(src.u[0]), float(src.u[-1]), float(src.v[0]), float(src.v[-1])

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


# ========================================================================= terrain
class Terrain:
    """The seabed as a world component: occupancy, distances, endpoints, reports, plots.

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
        self._fmax = None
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
                                              + (f", max_depth_m is {self.max_depth_m:g} m" if math.isfinite(self.max_depth_m) else ""))
        nz = int(math.ceil((z_top - z_lo) / dz - 1e-9))
        self.deepest_m = deepest
        self.grid = VoxelGrid((0.0, 0.0, z_top - nz * dz), (dx, dy, dz), (nx, ny, nz))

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
                extra = f" (region {_fmt_region(self.bathy.region)})"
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
            raise InputError(fld, f"{where} at depth {depth:g} m is shallower than world.terrain.min_depth_m = {self.min_depth_m:g} m")
        if depth > self.max_depth_m:
            raise InputError(fld, f"{where} at depth {depth:g} m is deeper than world.terrain.max_depth_m = {self.max_depth_m:g} m")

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

    def plot_surface(self, ax, max_cells: int = 80, cmap: str = "viridis_r", alpha: float = 0.85):
        """Draw the seabed (decimated to <= ``max_cells`` per axis) on a 3-D axis, coloured by depth."""
        import matplotlib.pyplot as plt
        from matplotlib.colors import Normalize

        b = self.bathy
        si = max(1, int(math.ceil((len(b.x_m) - 1) / max_cells)))
        sj = max(1, int(math.ceil((len(b.y_m) - 1) / max_cells)))
        ii = np.unique(np.r_[np.arange(0, len(b.x_m), si), len(b.x_m) - 1])
        jj = np.unique(np.r_[np.arange(0, len(b.y_m), sj), len(b.y_m) - 1])
        X, Y = np.meshgrid(b.x_m[ii], b.y_m[jj], indexing="ij")
        Z = np.minimum(b.elevation_m[np.ix_(ii, jj)], 0.0)
        Z = np.maximum(Z, self.grid.origin[2])
        depth = -Z
        norm = Normalize(vmin=0.0, vmax=max(float(depth.max()), 1e-9))
        colours = plt.get_cmap(cmap)(norm(depth))
        colours[..., 3] = alpha
        land = b.land_mask[np.ix_(ii, jj)]
        colours[land] = (0.55, 0.45, 0.3, 0.25)  # land and coast: faint, so paths stay visible
        return ax.plot_surface(X, Y, Z, facecolors=colours, rstride=1, cstride=1, linewidth=0,
                               antialiased=False, shade=False)


def terrain_grid(spec, base_dir: str | None = None) -> tuple[Terrain, VoxelGrid]:
    """The terrain and voxel grid of a :class:`~ftastar.world.scenario.WorldSpec` with ``terrain``."""
    if spec.size is not None:
        raise InputError("world.size", "not used with a terrain: the terrain's region (or data extent) sets the world's "
                                       "extent and its depth range sets the height; remove 'size'")
    if any(float(o) != 0.0 for o in spec.origin):
        raise InputError("world.origin", "not used with a terrain: the local frame's origin is the terrain's "
                                         "south-west corner at the sea surface; remove 'origin'")
    dx, dy, dz = (float(r) for r in spec.resolution_xyz)
    bathy = load_bathymetry(spec.terrain, (dx, dy), base_dir)
    terrain = Terrain(bathy, spec.terrain, dz)
    return terrain, terrain.grid
