"""Readers for the MovingAI 3D voxel benchmark formats (``.3dmap``, ``.3dscen``).

Formats: Brewer & Sturtevant, "Benchmarks for Pathfinding in 3D Voxel Space",
SoCS 2018.  ``voxel X Y Z`` then one blocked voxel ``x y z`` per line (or
``rev_voxel``: the listed voxels are the free ones).  Errors name the file and
line number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class VoxelMap:
    """A MovingAI map: ``blocked`` is a bool array of shape (X, Y, Z)."""

    blocked: np.ndarray
    path: str

    @property
    def shape(self) -> tuple[int, int, int]:
        nx, ny, nz = self.blocked.shape
        return int(nx), int(ny), int(nz)


@dataclass(frozen=True)
class VoxelScenario:
    """One benchmark problem: voxel start/goal and the published optimal cost."""

    index: int
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    optimal: float
    line: int


def _read_lines(path: str | Path) -> list[str]:
    p = Path(path)
    if not p.is_file():
        raise InputError(str(path), "file not found")
    try:
        return p.read_text().splitlines()
    except UnicodeDecodeError:
        raise InputError(str(path), "not a text file") from None


def read_3dmap(path: str | Path, check: Callable[[tuple[int, int, int]], None] | None = None) -> VoxelMap:
    """Read a ``.3dmap`` file into a :class:`VoxelMap`.

    Parameters
    ----------
    path : str or Path
    check : callable, optional
        Called with the header's grid size ``(X, Y, Z)`` before any array of that
        size is allocated; it raises (an InputError) to refuse a map too large for
        the machine.  Without it a map larger than 2**40 voxels is refused.
    """
    lines = _read_lines(path)
    if not lines:
        raise InputError(f"{path}:1", "empty file; expected header 'voxel X Y Z'")
    head = lines[0].split()
    if len(head) != 4 or head[0] not in ("voxel", "rev_voxel"):
        raise InputError(f"{path}:1", f"expected header 'voxel X Y Z', got {lines[0]!r}")
    try:
        dims = tuple(int(v) for v in head[1:])
    except ValueError:
        raise InputError(f"{path}:1", f"grid size must be three integers, got {lines[0]!r}") from None
    if min(dims) <= 0:
        raise InputError(f"{path}:1", f"grid size must be positive, got {dims}")
    shape = (dims[0], dims[1], dims[2])
    n_cells = float(dims[0]) * float(dims[1]) * float(dims[2])
    if n_cells > 2.0**40:
        raise InputError(f"{path}:1", f"grid size {dims[0]}x{dims[1]}x{dims[2]} is {n_cells:.3g} voxels, "
                                      f"at least {n_cells / 2**30:.3g} GiB; far beyond this machine")
    if check is not None:
        check(shape)
    body = lines[1:]
    try:
        arr = np.array([ln.split() for ln in body if ln.strip()], dtype=np.int64)
    except ValueError:
        arr = None
    if arr is None or (arr.size and arr.ndim != 2) or (arr.size and arr.shape[1] != 3):
        for n, ln in enumerate(body, start=2):
            parts = ln.split()
            if not parts:
                continue
            if len(parts) != 3 or not all(s.lstrip("-").isdigit() for s in parts):
                raise InputError(f"{path}:{n}", f"expected three integers 'x y z', got {ln!r}")
        raise InputError(str(path), "malformed voxel list")  # pragma: no cover
    arr = arr.reshape(-1, 3)
    bad = np.any((arr < 0) | (arr >= np.asarray(dims)), axis=1)
    if np.any(bad):
        nonempty = [n for n, ln in enumerate(body, start=2) if ln.strip()]
        n = nonempty[int(np.argmax(bad))]
        raise InputError(f"{path}:{n}", f"voxel {tuple(arr[np.argmax(bad)])} outside the grid {dims}")
    listed = np.zeros(shape, dtype=bool)
    listed[arr[:, 0], arr[:, 1], arr[:, 2]] = True
    blocked = ~listed if head[0] == "rev_voxel" else listed
    return VoxelMap(blocked, str(path))


def read_3dscen(path: str | Path) -> list[VoxelScenario]:
    """Read a ``.3dscen`` file (version 1, 8 fields per problem)."""
    lines = _read_lines(path)
    if not lines or lines[0].split() != ["version", "1"]:
        raise InputError(f"{path}:1", "expected 'version 1'")
    if len(lines) < 2 or not lines[1].strip():
        raise InputError(f"{path}:2", "expected the map file name")
    out: list[VoxelScenario] = []
    for n, ln in enumerate(lines[2:], start=3):
        parts = ln.split()
        if not parts:
            continue
        if len(parts) != 8:
            raise InputError(f"{path}:{n}", f"expected 8 fields 'sx sy sz gx gy gz optimal ratio', got {len(parts)}")
        try:
            v = [int(s) for s in parts[:6]]
            opt = float(parts[6])
        except ValueError:
            raise InputError(f"{path}:{n}", f"fields 1-6 must be integers and field 7 a number: {ln!r}") from None
        out.append(VoxelScenario(len(out), (v[0], v[1], v[2]), (v[3], v[4], v[5]), opt, n))
    return out
