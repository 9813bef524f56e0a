"""Bathymetry readers: matplotlib's topobathy sample, netCDF (GEBCO-style), GeoTIFF and numpy files.

Each reader returns a :class:`SourceGrid` -- node coordinates ascending, values
indexed ``[u, v]`` (x/longitude, y/latitude) -- or raises a one-line
:class:`~ftastar.errors.InputError` naming ``world.terrain.source`` (or the field
at fault).  Conventions: see :mod:`ftastar.world.terrain`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...formatting import clip_message

#: Fill value of matplotlib's ``topobathy.npz`` sample (coast cells without data).
TOPOBATHY_FILL = -1.0
#: Name of the bundled sample source.
TOPOBATHY = "topobathy"

#: Fields named in the readers' errors.
F_SRC = "world.terrain.source"
F_REGION = "world.terrain.region"
F_VAR = "world.terrain.variable"
F_CELL = "world.terrain.cell_size_m"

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


def _from_rows(elev_rows, x, y, xname: str, yname: str, geographic: bool, name: str, field_: str = F_SRC,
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
def topobathy_path() -> Path:
    """Where matplotlib keeps its ``topobathy.npz`` sample (found without importing matplotlib)."""
    from importlib.util import find_spec

    spec = find_spec("matplotlib")
    if spec is None or not spec.submodule_search_locations:
        raise InputError(F_SRC, f"'{TOPOBATHY}' is matplotlib's sample data, and matplotlib is not installed")
    for root in spec.submodule_search_locations:
        p = Path(root) / "mpl-data" / "sample_data" / "topobathy.npz"
        if p.is_file():
            return p
    raise InputError(F_SRC, "matplotlib's sample data file topobathy.npz was not found; give a bathymetry file")


def read_topobathy() -> SourceGrid:
    """matplotlib's bundled ``topobathy.npz`` (``topo`` (lat, lon) metres, longitude in degrees east)."""
    with np.load(topobathy_path(), allow_pickle=False) as d:
        lon = np.asarray(d["longitude"], dtype=np.float64)
        lat = np.asarray(d["latitude"], dtype=np.float64)
        topo = np.asarray(d["topo"])
    src = _from_rows(topo, lon, lat, "longitude", "latitude", True, TOPOBATHY)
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
        raise InputError(F_SRC, f"cannot read {path} as netCDF ({'; '.join(errors)})")
    with ds:
        names = [str(n) for n in ds.variables]

        def find(cands, what):
            for c in cands:
                if c in ds.variables and ds[c].ndim == 1:
                    return c
            raise InputError(F_SRC, f"{path.name}: no {what} coordinate (looked for {', '.join(cands)}); "
                                     f"variables found: {', '.join(names) or 'none'}")

        xname = find(_LON_NAMES, "longitude/x")
        yname = find(_LAT_NAMES, "latitude/y")
        if variable is not None:
            if variable not in ds.data_vars:
                raise InputError(F_VAR, f"{path.name} has no variable {variable!r}; variables found: {', '.join(names)}")
            vname = variable
        else:
            found = next((c for c in _ELEV_NAMES if c in ds.data_vars), None)
            if found is None:
                raise InputError(
                    F_VAR,
                    f"{path.name} has no elevation variable (looked for {', '.join(_ELEV_NAMES)}); "
                    f"variables found: {', '.join(names)}; name the elevation with world.terrain.variable",
                )
            vname = found
        da = ds[vname]
        da = da.squeeze(drop=True) if da.ndim > 2 else da
        xdim, ydim = ds[xname].dims[0], ds[yname].dims[0]
        if set(da.dims) != {xdim, ydim}:
            raise InputError(
                F_SRC,
                f"{path.name}: variable {vname!r} has dimensions {da.dims} and shape {da.shape}, which do not "
                f"match the coordinates {yname!r} ({ydim}, {ds[yname].size}) and {xname!r} ({xdim}, {ds[xname].size})",
            )
        x = ds[xname].values
        y = ds[yname].values
        geo_x, geo_y = _is_degrees(ds[xname], x), _is_degrees(ds[yname], y)
        if geo_x != geo_y:
            raise InputError(F_SRC, f"{path.name}: {xname!r} and {yname!r} are in different units")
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
        raise InputError(F_SRC, f"cannot read {path} as GeoTIFF ({err})") from None
    with src:
        T = src.transform
        if T.b != 0 or T.d != 0:
            raise InputError(F_SRC, f"{path.name}: rotated or sheared rasters are not supported (transform {tuple(T)[:6]})")
        if src.crs is None:
            raise InputError(F_SRC, f"{path.name} has no CRS; give a geographic (e.g. EPSG:4326) or metric projected CRS")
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
        raise InputError(F_SRC, f"{path.name}: projected CRS units must be metres (got a factor {unit} m per unit)")
    return _from_rows(band, x, y, "x", "y", False, path.name, crs=pcrs)


def read_numpy(path: Path, cell_size_m: float | None) -> SourceGrid:
    """``.npz`` with ``elevation`` (rows = y) and optional ``x_m``/``y_m`` or ``lat``/``lon``;
    ``.npy``: a plain elevation array (row 0 south, column 0 west) with ``cell_size_m``."""
    try:
        data = np.load(path, allow_pickle=False)
        if isinstance(data, np.ndarray):
            keys, elev = {}, data
        else:
            with data:  # members load lazily: an object array fails here, not in np.load
                keys = {k: np.asarray(data[k]) for k in data.files}
            if "elevation" not in keys:
                raise InputError(F_SRC, f"{path.name} has no 'elevation' array; "
                                        f"arrays found: {', '.join(keys) or 'none'}")
            elev = keys["elevation"]
    except InputError:
        raise
    except Exception as err:  # zip, header or pickle errors of a broken or hostile file
        raise InputError(F_SRC, clip_message(f"cannot read {path.name}: {err} (give numeric arrays; "
                                             f"object arrays are refused)")) from None
    for name, arr in keys.items() if keys else (("elevation", elev),):
        if arr.dtype.kind not in "biuf":
            raise InputError(F_SRC, f"{path.name}: array {name!r} has dtype {arr.dtype}; numbers are required")
    if elev.ndim != 2:
        raise InputError(F_SRC, f"{path.name}: elevation must be a 2-D array (got shape {elev.shape})")
    lat = keys.get("lat", keys.get("latitude"))
    lon = keys.get("lon", keys.get("longitude"))
    if "x_m" in keys or "y_m" in keys:
        if "x_m" not in keys or "y_m" not in keys:
            raise InputError(F_SRC, f"{path.name}: give both 'x_m' and 'y_m'")
        return _from_rows(elev, keys["x_m"], keys["y_m"], "x_m", "y_m", False, path.name)
    if lat is not None or lon is not None:
        if lat is None or lon is None:
            raise InputError(F_SRC, f"{path.name}: give both 'lat' and 'lon'")
        return _from_rows(elev, lon, lat, "lon", "lat", True, path.name)
    if cell_size_m is None:
        raise InputError(F_CELL, f"{path.name} has no coordinates: give world.terrain.cell_size_m (metres between samples)")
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
            raise InputError(F_SRC, f"{source!r} is not a file; give '{TOPOBATHY}' (matplotlib's sample) or a "
                                     f".nc, .tif/.tiff, .npz or .npy file")
        ext = path.suffix.lower()
        if ext in (".nc", ".nc4", ".netcdf", ".grd"):
            src = read_netcdf(path, spec.variable)
        elif ext in (".tif", ".tiff"):
            src = read_geotiff(path)
        elif ext in (".npz", ".npy"):
            src = read_numpy(path, spec.cell_size_m)
        else:
            raise InputError(F_SRC, f"unknown bathymetry format {ext!r} ({path.name}); allowed: .nc, .tif, .tiff, .npz, .npy")
    if spec.land_value is not None:
        src.fill_value = float(spec.land_value)
    if src.geographic:
        _normalise_lon(src)
    return src


def _normalise_lon(src: SourceGrid) -> None:
    """Longitudes to -180..180 when that keeps them ascending (0..360 data otherwise stay)."""
    if src.u[-1] > 180.0 and src.u[0] >= 180.0:
        src.u = src.u - 360.0
