"""Voxel grid geometry: the one world <-> voxel convention used everywhere.

Convention
----------
A grid has an ``origin`` (the world box's minimum corner, metres), a per-axis
``resolution`` ``(dx, dy, dz)`` in metres and a ``shape`` ``(nx, ny, nz)``.
Voxel ``(i, j, k)`` is the half-open box
``[origin + (i, j, k) * d, origin + (i + 1, j + 1, k + 1) * d)``; its *centre*
``origin + (i + 0.5, j + 0.5, k + 0.5) * d`` is the point a grid planner
visits.  ``world_to_voxel`` is therefore ``floor((p - origin) / d)``.

Arrays over the grid are indexed ``[i, j, k]`` (x, y, z), C order.  Arrays that
a compiled search reads are *padded*: one extra layer on every face
(shape ``(nx + 2, ny + 2, nz + 2)``), so the kernel needs no bounds checks.  The
padding of an occupancy array is blocked.  ``interior(a)`` is the unpadded view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: Bytes per voxel the A* search needs (g float64, stamp uint32, parent uint8).
SEARCH_BYTES_PER_VOXEL = 13
#: Bytes per voxel of a world: raw and inflated occupancy (uint8, padded).
WORLD_BYTES_PER_VOXEL = 2
#: Bytes per voxel of a float32 safety field (padded).
FIELD_BYTES_PER_VOXEL = 4
#: Largest voxel count per axis a grid may have (indices stay far from int64 overflow).
MAX_AXIS_VOXELS = 2.0**31
#: Largest padded voxel count of a grid (flat indices stay far from int64 overflow).
MAX_VOXELS = 2.0**50


def bytes_per_voxel(with_field: bool = True) -> int:
    """Bytes per padded voxel a world needs to be built and searched."""
    return WORLD_BYTES_PER_VOXEL + SEARCH_BYTES_PER_VOXEL + (FIELD_BYTES_PER_VOXEL if with_field else 0)


def _fmt_bytes(n: float) -> str:
    if n >= 2**60:
        return f"{n / 2**60:.3g} EiB"
    return f"{n / 2**30:.1f} GiB"


def _product(values) -> float:
    """Product of a few floats without numpy's overflow warning (inf when it overflows)."""
    out = 1.0
    for v in values:
        out *= float(v)
    return out


def _fmt_log_bytes(log10_bytes: float) -> str:
    """A byte count given as its base-10 logarithm (so 1e900 bytes can be written)."""
    if log10_bytes < 21.0:
        return _fmt_bytes(10.0**log10_bytes)
    return f"10^{log10_bytes:.0f} bytes"


def _fmt_count(shape) -> str:
    return "x".join(f"{float(v):.0f}" if float(v) < 1e15 else f"{float(v):.3g}" for v in shape)


@dataclass(frozen=True)
class VoxelGrid:
    """Axis-aligned voxel grid.

    Parameters
    ----------
    origin : array_like, shape (3,)
        Minimum corner of the world box, metres.
    resolution : array_like, shape (3,)
        Voxel edge lengths ``(dx, dy, dz)``, metres.
    shape : tuple of int
        Number of voxels ``(nx, ny, nz)``.
    """

    origin: np.ndarray
    resolution: np.ndarray
    shape: tuple[int, int, int]

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=np.float64).reshape(3))
        object.__setattr__(self, "resolution", np.asarray(self.resolution, dtype=np.float64).reshape(3))
        object.__setattr__(self, "shape", tuple(int(n) for n in self.shape))

    @classmethod
    def from_size(cls, size_m, resolution_m, origin_m=(0.0, 0.0, 0.0), field: str = "world.size",
                  with_field: bool = True) -> VoxelGrid:
        """Grid covering a box of ``size_m`` metres at ``resolution_m``.

        The voxel count per axis is ``ceil(size / d)`` (sizes within 1e-9 of a
        multiple are not rounded up), so the grid covers at least the box.

        Parameters
        ----------
        size_m, resolution_m, origin_m : array_like
            Box size, voxel edge lengths and minimum corner, metres.
        field : str
            The input named when the grid is too large to describe at all.
        with_field : bool
            Whether the memory estimate in that error counts a safety field.

        Raises
        ------
        InputError
            When the voxel count is beyond any machine (it would overflow the
            integer index types): the message gives the estimate.
        """
        size = np.asarray(size_m, dtype=np.float64).reshape(3)
        res = np.broadcast_to(np.asarray(resolution_m, dtype=np.float64), (3,)).copy()
        n_f = np.ceil(size / res - 1e-9)
        if not np.all(np.isfinite(n_f)) or np.any(n_f > MAX_AXIS_VOXELS) or _product(n_f + 2) > MAX_VOXELS:
            log_need = sum(math.log10(float(v) + 2.0) for v in n_f) + math.log10(bytes_per_voxel(with_field))
            raise InputError(field, f"a {_fmt_count(n_f)} voxel world needs about {_fmt_log_bytes(log_need)} to "
                                    f"build and search, far beyond this machine; use a coarser resolution or a "
                                    f"smaller world")
        nx, ny, nz = (int(v) for v in n_f)
        return cls(np.asarray(origin_m, dtype=np.float64), res, (nx, ny, nz))

    # ------------------------------------------------------------------ sizes
    @property
    def n_voxels(self) -> int:
        nx, ny, nz = self.shape
        return nx * ny * nz

    @property
    def padded_shape(self) -> tuple[int, int, int]:
        nx, ny, nz = self.shape
        return nx + 2, ny + 2, nz + 2

    @property
    def n_padded(self) -> int:
        px, py, pz = self.padded_shape
        return px * py * pz

    @property
    def size_m(self) -> np.ndarray:
        """Extent of the grid, metres."""
        return self.resolution * np.asarray(self.shape)

    @property
    def upper_m(self) -> np.ndarray:
        """Maximum corner of the grid, metres."""
        return self.origin + self.size_m

    @property
    def voxel_half_diagonal_m(self) -> float:
        """Distance from a voxel centre to its corners, metres."""
        return 0.5 * float(np.linalg.norm(self.resolution))

    # ----------------------------------------------------------- conversions
    def world_to_voxel(self, points_m) -> np.ndarray:
        """Voxel index ``(i, j, k)`` containing each point (no bounds check)."""
        p = np.asarray(points_m, dtype=np.float64)
        return np.floor((p - self.origin) / self.resolution).astype(np.int64)

    def voxel_to_world(self, ijk) -> np.ndarray:
        """Centre of each voxel, metres."""
        v = np.asarray(ijk, dtype=np.float64)
        return self.origin + (v + 0.5) * self.resolution

    def axis_centres(self, axis: int, lo: int = 0, hi: int | None = None) -> np.ndarray:
        """Centres along one axis for indices ``lo..hi-1``, metres."""
        hi = self.shape[axis] if hi is None else hi
        return self.origin[axis] + (np.arange(lo, hi, dtype=np.float64) + 0.5) * self.resolution[axis]

    def contains(self, points_m) -> np.ndarray:
        """True where a point lies inside the grid box (upper faces excluded)."""
        p = np.atleast_2d(np.asarray(points_m, dtype=np.float64))
        return np.all((p >= self.origin) & (p < self.upper_m), axis=-1)

    def index_in_bounds(self, ijk) -> np.ndarray:
        v = np.atleast_2d(np.asarray(ijk))
        return np.all((v >= 0) & (v < np.asarray(self.shape)), axis=-1)

    def padded_flat_index(self, ijk) -> np.ndarray:
        """Flat index into a padded C-order array for voxel indices ``ijk``."""
        v = np.atleast_2d(np.asarray(ijk, dtype=np.int64)) + 1
        _, py, pz = self.padded_shape
        return (v[:, 0] * py + v[:, 1]) * pz + v[:, 2]

    def padded_flat_to_voxel(self, flat) -> np.ndarray:
        """Inverse of :meth:`padded_flat_index`."""
        f = np.asarray(flat, dtype=np.int64)
        _, py, pz = self.padded_shape
        k = f % pz
        j = (f // pz) % py
        i = f // (py * pz)
        return np.stack([i, j, k], axis=-1) - 1

    # ---------------------------------------------------------------- arrays
    def new_padded(self, dtype, fill=0, border=None) -> np.ndarray:
        """A padded array; ``border`` (default ``fill``) fills the padding layer."""
        a = np.full(self.padded_shape, fill, dtype=dtype)
        if border is not None and border != fill:
            a[0, :, :] = border
            a[-1, :, :] = border
            a[:, 0, :] = border
            a[:, -1, :] = border
            a[:, :, 0] = border
            a[:, :, -1] = border
        return a

    @staticmethod
    def interior(padded: np.ndarray) -> np.ndarray:
        """The unpadded view of a padded array."""
        return padded[1:-1, 1:-1, 1:-1]


def estimate_memory_bytes(grid: VoxelGrid, with_field: bool = True) -> int:
    """Bytes a world of this grid needs to be built and searched."""
    return grid.n_padded * bytes_per_voxel(with_field)


def available_memory_bytes() -> int:
    """Memory available to this process (MemAvailable, falls back to total)."""
    try:
        with open("/proc/meminfo") as fh:
            info = {line.split(":")[0]: int(line.split()[1]) * 1024 for line in fh}
        have = info.get("MemAvailable", info.get("MemTotal"))
        if have is not None:
            return have
    except OSError:  # pragma: no cover - non-Linux
        pass
    import os  # pragma: no cover - non-Linux

    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")  # pragma: no cover


def process_rss_bytes() -> int:
    """This process's resident memory now (bytes; 0 where /proc is missing)."""
    try:
        with open("/proc/self/statm") as fh:
            import os

            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):  # pragma: no cover - non-Linux
        return 0


#: Share of the available memory a run may use by default (``--max-memory``).
DEFAULT_MEMORY_FRACTION = 0.8


def parse_memory(text: str | float | int, field: str = "--max-memory") -> int:
    """Bytes of a memory size: ``8G``, ``500M``, ``1.5GiB``, ``2e9`` (bytes) or ``60%`` (of the available).

    Decimal and binary suffixes both mean powers of 1024 (K, M, G, T; an optional ``B``/``iB``).

    Raises
    ------
    InputError
        Naming ``field``, with what is allowed.
    """
    import re

    s = str(text).strip()
    m = re.fullmatch(r"([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(%|[kKmMgGtT]?)(?:i?[bB])?", s)
    if not m:
        raise InputError(field, f"must be a size such as 8G, 500M, 1.5GiB, 2e9 (bytes) or 60% of the available memory; "
                                f"got {s!r}")
    value = float(m.group(1))
    unit = m.group(2).upper()
    if unit == "%":
        if not 0 < value <= 100:
            raise InputError(field, f"a percentage must be in (0, 100]; got {s!r}")
        return int(value / 100.0 * available_memory_bytes())
    out = int(value * 1024 ** " KMGT".index(unit or " ")) if unit else int(value)
    if out < 2**20:
        raise InputError(field, f"must be at least 1M; got {s!r}")
    return out


def check_memory_bytes(need_bytes: float, field: str, what: str, fraction: float = 0.8) -> None:
    """Refuse a job whose estimated footprint exceeds ``fraction`` of free memory, before allocating.

    Parameters
    ----------
    need_bytes : float
        The estimate, bytes.
    field : str
        The input that decides the size (named in the error).
    what : str
        What needs the memory, e.g. ``"a 400x400x400 voxel world"``.
    fraction : float
        Share of the available memory a job may use.

    Raises
    ------
    InputError
        Naming ``field``, the estimate and the memory available.
    """
    have = available_memory_bytes()
    if need_bytes > fraction * have:
        raise InputError(
            field,
            f"{what} needs about {_fmt_bytes(need_bytes)} to build and search, but only "
            f"{have / 2**30:.1f} GiB is available (limit {fraction:.0%}); use a coarser resolution or a smaller world",
        )


def check_memory(grid: VoxelGrid, field: str = "world", fraction: float = 0.8, with_field: bool = True) -> None:
    """Refuse a grid whose estimated footprint exceeds ``fraction`` of free memory.

    Parameters
    ----------
    grid : VoxelGrid
    field : str
        The input that decides the size (named in the error).
    fraction : float
        Share of the available memory a world may use.
    with_field : bool
        Count a float32 safety field too.
    """
    check_memory_bytes(estimate_memory_bytes(grid, with_field), field,
                       f"a {grid.shape[0]}x{grid.shape[1]}x{grid.shape[2]} voxel world", fraction)
