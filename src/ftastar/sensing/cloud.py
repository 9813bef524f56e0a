"""The sensed-voxel obstacle: the union of a log-odds map's occupied voxels as cubes, with an exact signed distance.

:class:`SensedVoxels` implements the :class:`~ftastar.world.obstacles.Obstacle`
protocol, so it goes where a world's obstacles go (``world.obstacles.append``):
the block store rasterizes it and the safety field reads its distances through
``aabb()`` and ``signed_distance`` like any primitive.

The distance outside is exact: the minimum over all cubes of the point-to-box
distance, found through a bounding-box tree over the cubes in Morton order
(:mod:`ftastar.sensing.boxdist`: a node is skipped when its box is already no
nearer than the best cube, so nothing nearer is ever skipped).  Inside a voxel of the set the
value is minus the exact distance to the complement, computed the same way over
the free face-neighbours of the set (the union's boundary is made of their faces).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ..formatting import fmt_point
from ..world.grid import VoxelGrid
from ..world.obstacles import Mesh
from ..world.validity import Occupancy, points_free
from .boxdist import BoxSet, box_distances, box_set, point_set
from .logodds import sorted_unique

_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.int64)


def _not_excluded(grid: VoxelGrid, vox, exclude: Occupancy | None) -> np.ndarray:
    """Voxel rows (int (K, 3)) whose centre is free in ``exclude`` (all of them for None)."""
    v = np.asarray(vox, dtype=np.int64).reshape(-1, 3)
    if exclude is not None and len(v):
        v = v[points_free(exclude, np.ascontiguousarray(grid.origin + (v + 0.5) * grid.resolution))]
    return v


def _window(w_lo, w_hi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi) as int64 voxel indices and the all-False bool array of the window ``lo .. hi - 1``."""
    lo = np.asarray(w_lo, dtype=np.int64)
    hi = np.asarray(w_hi, dtype=np.int64)
    return lo, hi, np.zeros(tuple(max(int(v), 0) for v in (hi - lo)), dtype=bool)


class SensedVoxels:
    """The union of sensed voxels as axis-aligned cubes of the grid's voxel size (an ``Obstacle``).

    Parameters
    ----------
    grid : VoxelGrid
        The grid the voxel indices refer to.
    voxels : array_like, int (K, 3)
        Voxel indices inside the grid (duplicates are dropped); may be empty.

    Notes
    -----
    ``signed_distance`` is exact outside (metres to the nearest cube) and minus the exact
    distance to the union's boundary inside; ``inf`` everywhere for an empty set.
    ``aabb()`` of an empty set is a zero-size box at the grid's origin.
    """

    kind = "sensed_voxels"

    def __init__(self, grid: VoxelGrid, voxels):
        v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
        shape = np.asarray(grid.shape, dtype=np.int64)
        if len(v) and (np.any(v < 0) or np.any(v >= shape)):
            raise ValueError("sensed voxels must lie inside the grid")
        self.grid = grid
        self._ny, self._nz = int(shape[1]), int(shape[2])
        self.keys = sorted_unique(self._key(v))
        self.voxels = self._unkey(self.keys)
        self._solid = box_set(grid.origin, grid.resolution, self.voxels)
        self._shell: BoxSet | None = None

    @classmethod
    def from_voxels(cls, grid: VoxelGrid, vox, exclude: Occupancy | None = None) -> SensedVoxels:
        """The obstacle of voxel indices ``vox`` (K, 3), e.g. ``LogOddsMap.occupied_voxels()``.

        Parameters
        ----------
        grid : VoxelGrid
        vox : array_like, int (K, 3)
        exclude : Occupancy, optional
            Voxels blocked here (on the same grid; e.g. the prior world's ``occupancy``,
            which the planners avoid already) are left out.
        """
        return cls(grid, _not_excluded(grid, vox, exclude))

    # ------------------------------------------------------------------ helpers
    def _key(self, v: np.ndarray) -> np.ndarray:
        return (v[:, 0] * self._ny + v[:, 1]) * self._nz + v[:, 2]

    def _unkey(self, k: np.ndarray) -> np.ndarray:
        return np.stack([k // (self._ny * self._nz), (k // self._nz) % self._ny, k % self._nz], axis=-1).astype(np.int64)

    def _centres(self, v: np.ndarray) -> np.ndarray:
        return self.grid.origin + (v + 0.5) * self.grid.resolution

    def contains_voxels(self, vox) -> np.ndarray:
        """True where voxel rows (K, 3) belong to the set (False outside the grid)."""
        v = np.asarray(vox, dtype=np.int64).reshape(-1, 3)
        ok = np.all((v >= 0) & (v < np.asarray(self.grid.shape)), axis=1)
        out = np.zeros(len(v), dtype=bool)
        if len(self.keys) and ok.any():
            k = self._key(v[ok])
            pos = np.minimum(np.searchsorted(self.keys, k), len(self.keys) - 1)
            out[ok] = self.keys[pos] == k
        return out

    def _shell_set(self) -> BoxSet:
        """The free face-neighbours of the set (cubes; outside the grid included)."""
        if self._shell is None:
            nb = (self.voxels[:, None, :] + _FACES[None, :, :]).reshape(-1, 3)
            nb = nb[~self.contains_voxels(nb)]
            # distinct rows through 1-D keys of the grid grown by one voxel (neighbours may lie outside)
            span = np.asarray(self.grid.shape, dtype=np.int64) + 2
            k = sorted_unique(((nb[:, 0] + 1) * span[1] + nb[:, 1] + 1) * span[2] + nb[:, 2] + 1)
            nb = np.stack([k // (span[1] * span[2]) - 1, (k // span[2]) % span[1] - 1, k % span[2] - 1], axis=-1)
            self._shell = box_set(self.grid.origin, self.grid.resolution, nb)
        return self._shell

    # ------------------------------------------------------------------ fast window test (map updates)
    def within_window(self, w_lo, w_hi, dist_m: float) -> np.ndarray:
        """Voxels of the window ``w_lo .. w_hi - 1`` whose centre is within ``dist_m`` of the set (bool).

        The same answer as ``signed_distance(centres) <= dist_m`` (the distance from a voxel centre
        to a cube of the grid is a function of the integer offset between them), found by stamping
        each sensed voxel's offset ball into the window instead of measuring every voxel: what a map
        update asks for after each ping.
        """
        w_lo, w_hi, out = _window(w_lo, w_hi)
        if out.size == 0 or len(self.voxels) == 0:
            return out
        stamp = _stamp(np.asarray(self.grid.resolution, dtype=np.float64), float(dist_m))
        reach = np.abs(stamp).max(axis=0)
        v = self.voxels
        near = np.all((v >= w_lo - reach) & (v < w_hi + reach), axis=1)
        _stamp_into(out, v[near] - w_lo, stamp)
        return out

    # ------------------------------------------------------------------ the Obstacle protocol
    @property
    def centre(self) -> np.ndarray:
        """Centre of the bounding box, metres."""
        lo, hi = self.aabb()
        return 0.5 * (lo + hi)

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """The cubes' bounding box (outer faces), metres."""
        g = self.grid
        if len(self.voxels) == 0:
            return g.origin.copy(), g.origin.copy()
        return g.origin + self.voxels.min(axis=0) * g.resolution, g.origin + (self.voxels.max(axis=0) + 1) * g.resolution

    def signed_distance(self, x, y, z) -> np.ndarray:
        """Signed distance (metres) to the union of cubes; broadcasts over numpy arrays.

        Parameters
        ----------
        x, y, z : array_like
            Coordinates, metres (broadcast together, e.g. a block's 1-D axes).

        Returns
        -------
        ndarray, float64, the broadcast shape
            Exact distance outside, 0 on the surface, minus the exact depth inside.
        """
        X, Y, Z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
        P = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=-1)
        d = box_distances(self._solid, P)
        on = np.nonzero(d == 0.0)[0]
        if len(on):
            g = self.grid
            vox = np.floor((P[on] - g.origin) / g.resolution).astype(np.int64)
            inner = on[self.contains_voxels(vox)]
            if len(inner):
                d[inner] = -box_distances(self._shell_set(), P[inner])
        return d.reshape(X.shape)

    def to_spec(self) -> dict[str, Any]:
        """A plain description (``type: sensed_voxels``, grid origin and resolution, the voxel rows).

        Not a scenario obstacle type: exports and reports read it; a scenario lists boxes.
        """
        g = self.grid
        return {"type": self.kind, "origin": [float(v) for v in g.origin],
                "resolution": [float(v) for v in g.resolution], "voxels": self.voxels.tolist()}

    def mesh(self, segments: int | None = None) -> Mesh:
        """The exposed faces of the cubes as triangles (``segments`` is ignored).

        Returns
        -------
        vertices : ndarray, (4F, 3)
        triangles : ndarray, int64 (2F, 3)
        """
        verts, tris = [], []
        res = self.grid.resolution
        n0 = 0
        for f in _FACES:
            exposed = self.voxels[~self.contains_voxels(self.voxels + f)]
            if len(exposed) == 0:
                continue
            a = int(np.nonzero(f)[0][0])
            b, c = [ax for ax in range(3) if ax != a]
            base = self.grid.origin + exposed * res
            base[:, a] += res[a] if f[a] > 0 else 0.0
            corners = np.zeros((len(exposed), 4, 3))
            for m, (u, v) in enumerate(((0, 0), (1, 0), (1, 1), (0, 1))):
                corners[:, m] = base
                corners[:, m, b] += u * res[b]
                corners[:, m, c] += v * res[c]
            idx = n0 + 4 * np.arange(len(exposed))[:, None]
            tris.append(np.concatenate([idx + np.array([0, 1, 2]), idx + np.array([0, 2, 3])]))
            verts.append(corners.reshape(-1, 3))
            n0 += 4 * len(exposed)
        if not verts:
            return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        return np.concatenate(verts), np.concatenate(tris).astype(np.int64)

    def describe(self) -> str:
        """One line: how many voxels, their size and box, metres."""
        lo, hi = self.aabb()
        return (f"sensed voxels: {len(self.voxels)} of {fmt_point(self.grid.resolution)} m, "
                f"box {fmt_point(lo)} .. {fmt_point(hi)} m")

    def volume_m3(self) -> float:
        """Volume, cubic metres (voxel count x voxel volume)."""
        return float(len(self.voxels) * np.prod(self.grid.resolution))

    def __len__(self) -> int:
        return len(self.voxels)


class SensedEchoes(SensedVoxels):
    """Sensed voxels whose surface is their mean echo point: the union of balls of radius ``pad_m`` there.

    The voxel set is a :class:`SensedVoxels` (its voxels, ``contains_voxels``, ``mesh`` and
    ``to_spec`` are the cubes'); the geometry the planner sees (``signed_distance``,
    ``within_window``, ``aabb``) is the balls. A voxel's cube reaches up to a voxel diagonal
    in front of the surface its echoes came from; their mean lies on it to within the range
    noise (D23 (9)).

    Parameters
    ----------
    grid : VoxelGrid
    voxels : array_like, int (K, 3)
        Voxel indices inside the grid.
    points_m : array_like, float (K, 3)
        One point per voxel row, metres (e.g. ``LogOddsMap.echo_means_m(voxels)``); for
        duplicate voxel rows the last point is kept.
    pad_m : float
        Radius of the ball round each point, metres (>= 0; the loop uses twice the sonar's
        range noise).

    Notes
    -----
    ``signed_distance`` is the exact distance to the nearest point minus ``pad_m`` (so it is
    exact outside the balls; inside it is negative, but not the depth into their union).
    """

    kind = "sensed_echoes"

    def __init__(self, grid: VoxelGrid, voxels, points_m, pad_m: float = 0.0):
        super().__init__(grid, voxels)
        v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
        P = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
        if len(P) != len(v) or not np.all(np.isfinite(P)):
            raise ValueError("points_m: one finite point per voxel row")
        if not (pad_m >= 0.0 and np.isfinite(pad_m)):
            raise ValueError(f"pad_m: must be a finite distance >= 0 m (got {pad_m})")
        self.pad_m = float(pad_m)
        self.points_m = np.zeros((len(self.keys), 3))
        if len(v):
            self.points_m[np.searchsorted(self.keys, self._key(v))] = P
        self._points = point_set(self.points_m, self.voxels)

    @classmethod
    def from_map(cls, lmap, pad_m: float = 0.0, exclude: Occupancy | None = None) -> SensedEchoes:
        """The obstacle of a log-odds map's occupied voxels at their mean echo points.

        Parameters
        ----------
        lmap : LogOddsMap
        pad_m : float
            Ball radius, metres.
        exclude : Occupancy, optional
            Voxels blocked here (the prior world's raw occupancy) are left out.
        """
        v = _not_excluded(lmap.grid, lmap.occupied_voxels(), exclude)
        return cls(lmap.grid, v, lmap.echo_means_m(v), pad_m)

    def within_window(self, w_lo, w_hi, dist_m: float) -> np.ndarray:
        """Voxels of the window ``w_lo .. w_hi - 1`` whose centre is within ``dist_m`` of the balls (bool).

        Bit for bit ``signed_distance(centres) <= dist_m``, found by visiting the voxels round each point.
        """
        w_lo, w_hi, out = _window(w_lo, w_hi)
        if out.size == 0 or len(self.points_m) == 0:
            return out
        g = self.grid
        _balls_into(out, w_lo, np.ascontiguousarray(g.origin, dtype=np.float64),
                    np.ascontiguousarray(g.resolution, dtype=np.float64), self.points_m, float(dist_m), self.pad_m)
        return out

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """The balls' bounding box, metres."""
        if len(self.points_m) == 0:
            return self.grid.origin.copy(), self.grid.origin.copy()
        return self.points_m.min(axis=0) - self.pad_m, self.points_m.max(axis=0) + self.pad_m

    def signed_distance(self, x, y, z) -> np.ndarray:
        """Distance (metres) to the nearest echo point minus ``pad_m``; broadcasts over numpy arrays."""
        X, Y, Z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
        P = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=-1)
        return (box_distances(self._points, P) - self.pad_m).reshape(X.shape)

    def to_spec(self) -> dict[str, Any]:
        """The voxel description plus the points (``points_m``) and ``pad_m``."""
        spec = super().to_spec()
        spec.update(points_m=self.points_m.tolist(), pad_m=self.pad_m)
        return spec

    def describe(self) -> str:
        """One line: how many echo points, the ball radius and their box, metres."""
        lo, hi = self.aabb()
        return f"sensed echoes: {len(self.points_m)} points, pad {self.pad_m:g} m, box {fmt_point(lo)} .. {fmt_point(hi)} m"


@njit(cache=True)
def _balls_into(out, w_lo, origin, res, P, dist_m, pad_m):
    """Mark window voxels (the window starts at voxel ``w_lo``) whose centre is within ``dist_m`` of a ball.

    Centres are ``origin + (index + 0.5) * res`` as ``VoxelGrid.axis_centres`` computes them, and the
    distance is summed as ``box_distances`` sums it, so the test matches ``signed_distance`` bit for bit.
    """
    nx, ny, nz = out.shape
    reach = dist_m + pad_m
    lo = np.empty(3, dtype=np.int64)
    hi = np.empty(3, dtype=np.int64)
    n = np.array([nx, ny, nz])
    for i in range(P.shape[0]):
        skip = False
        for a in range(3):  # window indices whose centre may lie within reach of the point (one voxel of slack)
            lo[a] = max(int(np.floor((P[i, a] - reach - origin[a]) / res[a] - 0.5)) - w_lo[a], 0)
            hi[a] = min(int(np.ceil((P[i, a] + reach - origin[a]) / res[a] - 0.5)) - w_lo[a], n[a] - 1)
            if lo[a] > hi[a]:
                skip = True
        if skip:
            continue
        for a0 in range(lo[0], hi[0] + 1):
            g0 = abs(P[i, 0] - (origin[0] + (float(a0 + w_lo[0]) + 0.5) * res[0]))
            for a1 in range(lo[1], hi[1] + 1):
                g1 = abs(P[i, 1] - (origin[1] + (float(a1 + w_lo[1]) + 0.5) * res[1]))
                for a2 in range(lo[2], hi[2] + 1):
                    if out[a0, a1, a2]:
                        continue
                    g2 = abs(P[i, 2] - (origin[2] + (float(a2 + w_lo[2]) + 0.5) * res[2]))
                    if np.sqrt(g0 * g0 + g1 * g1 + g2 * g2) - pad_m <= dist_m:
                        out[a0, a1, a2] = True


def _stamp(res: np.ndarray, dist_m: float) -> np.ndarray:
    """Integer offsets (S, 3) whose voxel centre lies within ``dist_m`` of the cube at the origin voxel."""
    n = np.floor(dist_m / res + 0.5).astype(np.int64) + 1
    axes = [np.arange(-k, k + 1) for k in n]
    O = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    gap = np.maximum(np.abs(O) - 0.5, 0.0) * res
    return O[np.sqrt((gap * gap).sum(axis=1)) <= dist_m]


@njit(cache=True)
def _stamp_into(out, vox, stamp):
    nx, ny, nz = out.shape
    for i in range(vox.shape[0]):
        for j in range(stamp.shape[0]):
            a = vox[i, 0] + stamp[j, 0]
            b = vox[i, 1] + stamp[j, 1]
            c = vox[i, 2] + stamp[j, 2]
            if 0 <= a < nx and 0 <= b < ny and 0 <= c < nz:
                out[a, b, c] = True
