"""Seeded synthetic seabeds: fractal relief with ridges and pinnacles, written as CF-1.8 netCDF.

The surface is the sum of three parts, all vectorised over the grid (loops run
only over the handful of ridges and pinnacles):

* **fractal relief** -- a fractional-Brownian surface by spectral synthesis:
  real white noise taken to the 2-D Fourier domain (numpy rfft2), amplitude ``|k|**-(H + 1)``
  (power spectrum ``|k|**-(2H + 2)``, Hurst exponent ``H`` in (0, 1): small ``H``
  is rough, large ``H`` smooth), the mean removed and the standard deviation
  scaled to ``relief_m`` exactly;
* **ridges** -- straight crests of random position, azimuth and length with a
  sharp (``(1 - d/w)**2``) cross-profile and tapered ends, heights about
  ``2 * relief_m``;
* **pinnacles** -- steep Gaussian seamounts (sigma 2..5 cells) of height about
  ``pinnacle_height_m``.

The sum is shifted so that the mean elevation is exactly ``-depth_m``.
Elevation is metres, **positive up** (the seabed is negative), the convention of
:mod:`ftastar.world.terrain`; the file's ``elevation`` variable has
``standard_name: height_above_mean_sea_level``, ``positive: up``.
The file's coordinates ``x``/``y`` are projected metres (node-registered, the
first sample at 0 m), so the normal terrain loader reads it as plain metric
data whose local frame equals the file's (offset 0).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..outputs import atomic_path

#: CF standard name of the ``elevation`` variable: height above mean sea level, metres, up positive.
STANDARD_NAME = "height_above_mean_sea_level"
#: Largest grid accepted (cells), so a typo cannot ask for terabytes.
MAX_CELLS = 20_000 * 20_000


@dataclass(frozen=True)
class SeabedParams:
    """Parameters of a synthetic seabed (all lengths in metres).

    Attributes
    ----------
    nx, ny : int
        Samples along x (east) and y (north); at least 16 each.
    cell_size_m : float
        Spacing of the samples, metres (> 0).
    depth_m : float
        Mean depth of the seabed below the surface, metres (> 0): mean elevation is ``-depth_m``.
    relief_m : float
        Standard deviation of the fractal relief, metres (>= 0).
    hurst : float
        Hurst exponent of the fractal relief, in (0, 1): 0.3 rough, 0.8 smooth.
    ridges : int
        Number of linear ridges (>= 0).
    pinnacles : int
        Number of steep Gaussian pinnacles (>= 0).
    pinnacle_height_m : float or None
        Typical pinnacle height above the surrounding seabed; default ``4 * relief_m`` (at least 5 m).
    seed : int
        Seed of the random draw; the same parameters and seed give the identical array.
    """

    nx: int = 512
    ny: int = 512
    cell_size_m: float = 2.0
    depth_m: float = 80.0
    relief_m: float = 5.0
    hurst: float = 0.7
    ridges: int = 3
    pinnacles: int = 5
    pinnacle_height_m: float | None = None
    seed: int = 0

    def validate(self) -> None:
        """Raise :class:`~ftastar.errors.InputError` naming the CLI option of the first bad value."""
        if self.nx < 16 or self.ny < 16:
            raise InputError("--cells", f"must be at least 16 x 16 samples, got {self.nx} x {self.ny}")
        if self.nx * self.ny > MAX_CELLS:
            raise InputError("--cells", f"{self.nx} x {self.ny} samples is more than the {MAX_CELLS:.3g} allowed")
        for opt, v, ok, want in (
            ("--cell-size", self.cell_size_m, self.cell_size_m > 0, "> 0"),
            ("--depth", self.depth_m, self.depth_m > 0, "> 0"),
            ("--relief", self.relief_m, self.relief_m >= 0, ">= 0"),
            ("--hurst", self.hurst, 0.0 < self.hurst < 1.0, "in (0, 1)"),
            ("--ridges", self.ridges, self.ridges >= 0, ">= 0"),
            ("--pinnacles", self.pinnacles, self.pinnacles >= 0, ">= 0"),
        ):
            if not (math.isfinite(float(v)) and ok):
                raise InputError(opt, f"must be {want}, got {v!r}")
        if self.pinnacle_height_m is not None and not (math.isfinite(self.pinnacle_height_m)
                                                       and self.pinnacle_height_m > 0):
            raise InputError("--pinnacle-height", f"must be > 0, got {self.pinnacle_height_m!r}")

    @property
    def pinnacle_height(self) -> float:
        """The typical pinnacle height used, metres."""
        if self.pinnacle_height_m is not None:
            return float(self.pinnacle_height_m)
        return max(4.0 * self.relief_m, 5.0)


@dataclass
class Seabed:
    """A generated seabed.

    Attributes
    ----------
    x_m : (nx,) float64
        Sample x coordinates (east), metres, from 0.
    y_m : (ny,) float64
        Sample y coordinates (north), metres, from 0.
    elevation_m : (ny, nx) float32
        Elevation, metres, up positive (rows = y, columns = x, as in the file).
    params : SeabedParams
    features : dict
        Where the ridges and pinnacles are (metres), for reports and tests.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    elevation_m: np.ndarray
    params: SeabedParams
    features: dict = field(default_factory=dict)


def fractal_surface(ny: int, nx: int, hurst: float, rng: np.random.Generator) -> np.ndarray:
    """A zero-mean, unit-std fractional-Brownian surface ``(ny, nx)`` by spectral synthesis.

    Parameters
    ----------
    ny, nx : int
        Shape (rows, columns).
    hurst : float
        Hurst exponent in (0, 1); the amplitude spectrum falls as ``|k|**-(hurst + 1)``.
    rng : numpy.random.Generator
        Source of the white noise (consumed: ``ny * nx`` normal draws).

    Returns
    -------
    (ny, nx) float64 array
    """
    white = rng.standard_normal((ny, nx))
    spec = np.fft.rfft2(white)
    del white
    ky = np.fft.fftfreq(ny)[:, None]
    kx = np.fft.rfftfreq(nx)[None, :]
    k2 = ky * ky + kx * kx
    k2[0, 0] = 1.0  # the mean is removed below
    spec *= k2 ** (-(hurst + 1.0) / 2.0)
    spec[0, 0] = 0.0
    del k2
    z = np.fft.irfft2(spec, s=(ny, nx))
    del spec
    z -= z.mean()
    sd = float(z.std())
    if sd > 0:
        z /= sd
    return z


def _add_ridges(z: np.ndarray, x: np.ndarray, y: np.ndarray, n: int, height: float, cell: float,
                rng: np.random.Generator) -> list[dict]:
    """Add ``n`` straight ridges to ``z`` (rows = y) in place; returns their descriptions."""
    out = []
    X, Y = x[-1], y[-1]
    for _ in range(n):
        cx, cy = rng.uniform(0.1, 0.9) * X, rng.uniform(0.1, 0.9) * Y
        az = rng.uniform(0.0, math.pi)
        half_len = rng.uniform(0.2, 0.45) * max(X, Y)
        width = max(rng.uniform(0.02, 0.05) * min(X, Y), 4.0 * cell)
        h = height * rng.uniform(0.6, 1.4)
        ux, uy = math.cos(az), math.sin(az)
        # row by row keeps the temporaries to one (nx,) strip per row block
        for r0 in range(0, len(y), 512):
            yy = y[r0:r0 + 512, None] - cy
            xx = x[None, :] - cx
            along = xx * ux + yy * uy
            across = np.abs(-xx * uy + yy * ux)
            prof = np.clip(1.0 - across / width, 0.0, None) ** 2
            taper = np.clip((half_len - np.abs(along)) / (0.3 * half_len), 0.0, 1.0)
            z[r0:r0 + 512] += h * prof * taper * taper * (3.0 - 2.0 * taper)
        out.append({"centre_m": [float(cx), float(cy)], "azimuth_deg": math.degrees(az),
                    "half_length_m": float(half_len), "width_m": float(width), "height_m": float(h)})
    return out


def _add_pinnacles(z: np.ndarray, x: np.ndarray, y: np.ndarray, n: int, height: float, cell: float,
                   rng: np.random.Generator) -> list[dict]:
    """Add ``n`` Gaussian pinnacles to ``z`` in place (each on a window of +-5 sigma)."""
    out = []
    for _ in range(n):
        cx, cy = rng.uniform(0.05, 0.95) * x[-1], rng.uniform(0.05, 0.95) * y[-1]
        sigma = rng.uniform(2.0, 5.0) * cell
        h = height * rng.uniform(0.7, 1.3)
        i0, i1 = np.searchsorted(x, [cx - 5 * sigma, cx + 5 * sigma])
        j0, j1 = np.searchsorted(y, [cy - 5 * sigma, cy + 5 * sigma])
        dx2 = (x[i0:i1] - cx) ** 2
        dy2 = (y[j0:j1] - cy) ** 2
        z[j0:j1, i0:i1] += h * np.exp(-(dy2[:, None] + dx2[None, :]) / (2.0 * sigma * sigma))
        out.append({"centre_m": [float(cx), float(cy)], "sigma_m": float(sigma), "height_m": float(h)})
    return out


def generate_seabed(params: SeabedParams) -> Seabed:
    """Draw a seabed: fractal relief + ridges + pinnacles, mean elevation ``-depth_m``.

    Parameters
    ----------
    params : SeabedParams
        Validated first (InputError naming the CLI option of a bad value).

    Returns
    -------
    Seabed
        Elevation as float32 metres, up positive, rows = y.
    """
    params.validate()
    rng = np.random.default_rng(params.seed)
    p = params
    x = np.arange(p.nx, dtype=np.float64) * p.cell_size_m
    y = np.arange(p.ny, dtype=np.float64) * p.cell_size_m
    z = fractal_surface(p.ny, p.nx, p.hurst, rng)
    z *= p.relief_m
    ridges = _add_ridges(z, x, y, p.ridges, max(2.0 * p.relief_m, 2.0), p.cell_size_m, rng)
    pins = _add_pinnacles(z, x, y, p.pinnacles, p.pinnacle_height, p.cell_size_m, rng)
    z += -p.depth_m - z.mean()
    elev = z.astype(np.float32)
    del z
    return Seabed(x, y, elev, p, {"ridges": ridges, "pinnacles": pins})


def seabed_dataset(seabed: Seabed, history: str = ""):
    """The seabed as a CF-1.8 :class:`xarray.Dataset` (``elevation(y, x)``, metres, up positive)."""
    import xarray as xr

    p = seabed.params
    e = seabed.elevation_m
    ds = xr.Dataset(
        {"elevation": (("y", "x"), e, {
            "standard_name": STANDARD_NAME,
            "long_name": "seabed elevation (positive up; depth = -elevation)",
            "units": "m",
            "positive": "up",
            "actual_range": np.array([float(e.min()), float(e.max())], dtype=np.float32),
        })},
        coords={
            "x": ("x", seabed.x_m, {"standard_name": "projection_x_coordinate", "long_name": "x (east)",
                                    "units": "m", "axis": "X"}),
            "y": ("y", seabed.y_m, {"standard_name": "projection_y_coordinate", "long_name": "y (north)",
                                    "units": "m", "axis": "Y"}),
        },
        attrs={
            "Conventions": "CF-1.8",
            "title": "ftastar synthetic seabed",
            "source": "ftastar.experiments.seabed.generate_seabed (fBm spectral synthesis + ridges + pinnacles)",
            "history": history or "generated by ftastar.experiments.seabed",
            "comment": "plain metric grid (no geographic reference); x, y node-registered from 0 m",
            "seed": int(p.seed),
            **{f"ftastar_{k}": (v if v is not None else "default") for k, v in asdict(p).items() if k != "seed"},
        },
    )
    return ds


def write_seabed(seabed: Seabed, path: str | Path, option: str = "--out", history: str = "") -> Path:
    """Write the seabed as CF netCDF (netCDF4 engine, zlib level 1) atomically; returns the path."""
    ds = seabed_dataset(seabed, history)
    enc = {"elevation": {"dtype": "float32", "zlib": True, "complevel": 1, "_FillValue": None},
           "x": {"_FillValue": None}, "y": {"_FillValue": None}}
    with atomic_path(path, option) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=enc)
    return Path(path)


def seabed_scenario(seabed: Seabed, source: str, min_altitude_m: float = 5.0, dz_m: float = 1.0,
                    name: str | None = None, planner: str = "improved-ft-astar") -> dict:
    """A scenario dict over the seabed file ``source``: corner to corner at a safe altitude.

    Start and goal sit 3 % of the extent in from the south-west and north-east
    corners, ``min_altitude_m + 2 m + 4 dz`` above the highest seabed within
    five cells (so the vehicle's radius and margin fit too).  The horizontal
    resolution is the cell size, the vertical ``dz_m``.
    """
    p = seabed.params
    e = seabed.elevation_m

    def point(fx: float, fy: float) -> list[float]:
        i = int(round(fx * (p.nx - 1)))
        j = int(round(fy * (p.ny - 1)))
        top = float(e[max(j - 5, 0):j + 6, max(i - 5, 0):i + 6].max())
        return [float(seabed.x_m[i]), float(seabed.y_m[j]), round(top + min_altitude_m + 2.0 + 4.0 * dz_m, 3)]

    return {
        "name": name or f"seabed-{p.nx}x{p.ny}-s{p.seed}",
        "description": f"synthetic seabed {source} (seed {p.seed}), corner to corner at >= {min_altitude_m:g} m altitude",
        "world": {"resolution": [p.cell_size_m, p.cell_size_m, dz_m],
                  "terrain": {"source": source, "min_altitude_m": min_altitude_m}},
        "start": point(0.03, 0.03),
        "goal": point(0.97, 0.97),
        "planner": {"name": planner},
    }
