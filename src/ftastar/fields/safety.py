"""Safety potential field around obstacles, paper eq. 18-19.

Eq. 18 is a Gaussian centred on an obstacle's centre,
``E0 = b / (2 pi sx sy sz) * exp(-(x-xt)^2/(2 sx^2) - ...)``.  For a large or
non-spherical obstacle the centre is the wrong reference: the potential at the
surface of a 40 m box would depend on where on the box one stands.  So the
default *surface* form is the same Gaussian of the distance ``d`` to the
obstacle surface (from the exact signed distance of the primitive, the Euclidean
distance transform of a voxel map, or the terrain's distance)::

    E(p) = A * exp(-d(p)^2 / (2 sigma'^2)),  d = max(signed_distance, 0)

with ``A = b / (2 pi sx sy sz)`` the value at the surface (and inside).  The
literal *centre* form of eq. 18 is kept as ``form="centre"``.  Eq. 19 grows the
radius of influence with the vehicle's motion:
``sigma' = sigma (1 + k_v |v| + k_a |dv/dt| + k_tau ||tau + tau_E||)``, with the
propulsion force ``tau`` and the environmental force ``tau_E`` as vectors
(:class:`Motion`).

Obstacle contributions are summed (superposition of potentials, as in the
driving-safety-field literature the paper builds on, ref. [29]); ``combine="max"``
keeps the strongest only.  Values below ``cutoff * A`` are dropped, so only the
shell within ``sigma' sqrt(2 ln(1/cutoff))`` of an obstacle is computed.
The field is float32 on the padded grid, ready for the search kernel.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..world.grid import VoxelGrid
from ..world.obstacles import iter_blocks, voxel_range
from ..world.validity import FIELD_REQUESTED, FIELD_UNFILLED, FIELD_ZERO, FieldView, dense_field_view, need_array, needed_blocks
from .surface_potential import cut_limit, gaussian, surface_potential


@dataclass(frozen=True)
class SafetyFieldParams:
    """Parameters of the safety field (eq. 18-19).

    Attributes
    ----------
    sigma_m : float
        Initial radius of influence sigma (metres), eq. 19.
    k_v : float
        Growth per unit speed (s/m).
    k_a : float
        Growth per unit acceleration (s^2/m).
    k_tau : float
        Growth per newton of ``||tau + tau_E||`` (1/N).
    amplitude : float
        A = b / (2 pi sx sy sz): the potential at an obstacle surface (dimensionless).
    form : {"surface", "centre"}
    combine : {"sum", "max"}
    cutoff : float
        Relative threshold below which the field is zero.
    """

    sigma_m: float = 5.0
    k_v: float = 0.4
    k_a: float = 0.5
    k_tau: float = 0.005
    amplitude: float = 1.0
    form: str = "surface"
    combine: str = "sum"
    cutoff: float = 1e-3

    def __post_init__(self):
        if self.sigma_m <= 0:
            raise ValueError(f"sigma_m must be > 0 (got {self.sigma_m})")
        for k in ("k_v", "k_a", "k_tau", "amplitude"):
            if getattr(self, k) < 0:
                raise ValueError(f"{k} must be >= 0 (got {getattr(self, k)})")
        if self.form not in ("surface", "centre"):
            raise ValueError(f"form must be 'surface' or 'centre' (got {self.form!r})")
        if self.combine not in ("sum", "max"):
            raise ValueError(f"combine must be 'sum' or 'max' (got {self.combine!r})")
        if not 0 < self.cutoff < 1:
            raise ValueError(f"cutoff must be in (0, 1) (got {self.cutoff})")


@dataclass(frozen=True)
class Motion:
    """The planned motion that widens the safety field (eq. 19's v, dv/dt, tau, tau_E).

    Attributes
    ----------
    speed_m_s : float
        Planned speed |v| (m/s).
    accel_m_s2 : float
        The vehicle's acceleration capability |dv/dt| (m/s^2), docs/decisions.md D7.
    thrust_n : tuple of 3 floats
        Propulsion force tau in the world frame (N): the surge thrust that holds the
        planned speed, along the planned direction of travel.
    env_force_n : tuple of 3 floats
        Environmental force tau_E in the world frame (N) that is the same everywhere; zero
        without one.
    env_force : object or None
        A local environmental force added to ``env_force_n`` where the field is evaluated:
        ``force_n(x, y, z) -> (..., 3)`` (N) and ``bound_n`` (an upper bound of its norm), e.g.
        :class:`ftastar.fields.current_force.CurrentDrag`.  The field then widens where the
        force is strong (eq. 19 per voxel, docs/currents.md); None: eq. 19 with one sigma'.
    """

    speed_m_s: float
    accel_m_s2: float = 0.0
    thrust_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    env_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    env_force: Any = None

    def __post_init__(self) -> None:
        for k in ("thrust_n", "env_force_n"):
            v = tuple(float(x) for x in np.broadcast_to(np.asarray(getattr(self, k), dtype=np.float64), (3,)))
            if not all(math.isfinite(x) for x in v):
                raise ValueError(f"{k} must be a finite 3-vector (N); got {v}")
            object.__setattr__(self, k, v)
        object.__setattr__(self, "speed_m_s", float(self.speed_m_s))
        object.__setattr__(self, "accel_m_s2", float(self.accel_m_s2))

    @property
    def force_norm_n(self) -> float:
        """``||tau + tau_E||`` (N)."""
        return float(np.linalg.norm(np.add(self.thrust_n, self.env_force_n)))


def dynamic_sigma(params: SafetyFieldParams, motion: Motion) -> float:
    """Eq. 19: the radius of influence grown by speed, acceleration and force (metres).

    Without the local force ``motion.env_force`` (see :func:`local_sigma` for it).
    """
    return params.sigma_m * (1.0 + params.k_v * abs(motion.speed_m_s) + params.k_a * abs(motion.accel_m_s2)
                             + params.k_tau * motion.force_norm_n)


def sigma_bounds(params: SafetyFieldParams, motion: Motion) -> tuple[float, float]:
    """Least and largest sigma' over the world (metres): they differ only with a local force."""
    s = dynamic_sigma(params, motion)
    if motion.env_force is None:
        return s, s
    f = float(motion.env_force.bound_n)
    base = s - params.sigma_m * params.k_tau * motion.force_norm_n
    lo = base + params.sigma_m * params.k_tau * max(0.0, motion.force_norm_n - f)
    return lo, base + params.sigma_m * params.k_tau * (motion.force_norm_n + f)


def local_sigma(params: SafetyFieldParams, motion: Motion, x, y, z):
    """Eq. 19 at positions (metres, arrays broadcast): ``||tau + tau_E + tau_E(p)||`` per point.

    Returns the scalar :func:`dynamic_sigma` when the motion has no local force.
    """
    if motion.env_force is None:
        return dynamic_sigma(params, motion)
    f = motion.env_force.force_n(x, y, z) + np.add(motion.thrust_n, motion.env_force_n)
    base = 1.0 + params.k_v * abs(motion.speed_m_s) + params.k_a * abs(motion.accel_m_s2)
    return params.sigma_m * (base + params.k_tau * np.sqrt((f * f).sum(-1)))


def cutoff_distance(params: SafetyFieldParams, sigma_eff_m: float) -> float:
    """Distance from the surface beyond which the field is below ``cutoff * A`` (metres)."""
    return sigma_eff_m * math.sqrt(2.0 * math.log(1.0 / params.cutoff))


@dataclass(frozen=True)
class WorldFaces:
    """The world box's six faces as a source of the field (``world.boundary_field``, D26).

    Its distance is the distance from a point to the outside of the box ``lo .. hi``
    (metres, positive inside): the nearest face's.  A field source only; the faces are not
    obstacles (not inflated, not in ``world.obstacles``, not in clearances or reports).
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    kind: str = "world-faces"

    def signed_distance(self, x, y, z) -> np.ndarray:
        """Distance (metres) from each point to the nearest face: positive inside the box, negative outside."""
        per_axis = [np.minimum(c - lo, hi - c) for c, lo, hi in
                    zip((np.asarray(v, dtype=np.float64) for v in (x, y, z)), self.lo, self.hi)]
        return np.minimum(np.minimum(per_axis[0], per_axis[1]), per_axis[2])

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """The world box (metres): every voxel may be near a face."""
        return np.asarray(self.lo, dtype=np.float64), np.asarray(self.hi, dtype=np.float64)


def _field_sources(world) -> list:
    """The analytic sources of the field, in the order their contributions are added.

    The faces come first, so that obstacles appended by a map update are still added last
    (:mod:`ftastar.fields.field_update` relies on that order for a fresh build's values).
    """
    faces = []
    if getattr(world, "boundary_field", False):
        g = world.grid
        lo, hi = g.origin, g.upper_m
        faces = [WorldFaces((float(lo[0]), float(lo[1]), float(lo[2])), (float(hi[0]), float(hi[1]), float(hi[2])))]
    return faces + list(world.obstacles) + ([world.terrain] if world.terrain is not None else [])


def _accumulate_window(world, params: SafetyFieldParams, sigma: float, dcut: float, out: np.ndarray,
                       window: tuple[np.ndarray, np.ndarray] | None, sources: list | None = None,
                       motion: Motion | None = None) -> int:
    """Add every analytic source's potential to ``out`` (float32, the window's voxel box); voxels evaluated.

    The same voxel centres, distances, float32 rounding, cut-off and source order as for
    the whole grid, so a block's values equal the dense field's bit for bit.  With a
    local force in ``motion`` sigma' is evaluated per voxel (:func:`local_sigma`).
    """
    local = motion is not None and motion.env_force is not None
    grid: VoxelGrid = world.grid
    A = params.amplitude
    floor = np.float32(params.cutoff * A)
    lim = cut_limit(params.cutoff, dcut)
    off = np.zeros(3, dtype=np.int64) if window is None else window[0]
    evaluated = 0
    for ob in (sources if sources is not None else _field_sources(world)):
        lo, hi = ob.aabb()
        for sl, xs, ys, zs in iter_blocks(grid, lo - dcut, hi + dcut, window=window):
            sig = local_sigma(params, motion, xs, ys, zs) if local and motion is not None else sigma
            if params.form == "surface" or not hasattr(ob, "centre"):
                e = surface_potential(ob, xs, ys, zs, sig, A, lim)
            else:
                c = ob.centre
                e = A * np.exp(-((xs - c[0]) ** 2 + (ys - c[1]) ** 2 + (zs - c[2]) ** 2) / (2 * sig * sig))
            evaluated += e.size
            e = e.astype(np.float32)
            e[e < floor] = 0.0
            osl = tuple(slice(si.start - o, si.stop - o) for si, o in zip(sl, off))
            if params.combine == "sum":
                out[osl] += e
            else:
                np.maximum(out[osl], e, out=out[osl])
    return evaluated


def build_safety_field(world, params: SafetyFieldParams, motion: Motion) -> tuple[np.ndarray, dict]:
    """The safety potential on the padded grid (float32) and build statistics.

    Only voxels within the cutoff distance of an obstacle are evaluated, block by
    block (numpy over x slabs); the voxel-map part uses scipy's exact Euclidean
    distance transform.
    """
    t0 = time.perf_counter()
    grid: VoxelGrid = world.grid
    sigma = dynamic_sigma(params, motion)
    dcut = cutoff_distance(params, sigma_bounds(params, motion)[1])
    A = params.amplitude
    field = grid.new_padded(np.float32, 0.0)
    inner = VoxelGrid.interior(field)
    evaluated = _accumulate_window(world, params, sigma, dcut, inner, None, motion=motion)
    if world.voxel_map is not None and world.voxel_map.blocked.any():
        from scipy.ndimage import distance_transform_edt

        d = distance_transform_edt(~world.voxel_map.blocked, sampling=grid.resolution)
        # centre-to-centre distance; the blocked voxel's face is half a voxel nearer
        d -= 0.5 * grid.resolution.min()
        sig = sigma
        if motion.env_force is not None:
            cx = grid.axis_centres(0)[:, None, None]
            cy = grid.axis_centres(1)[None, :, None]
            cz = grid.axis_centres(2)[None, None, :]
            sig = local_sigma(params, motion, cx, cy, cz)
        e = gaussian(d, sig, A).astype(np.float32)
        e[e < np.float32(params.cutoff * A)] = 0.0
        if params.combine == "sum":
            inner += e
        else:
            np.maximum(inner, e, out=inner)
        evaluated += d.size
        del d, e
    stats = {"sigma_eff_m": sigma, "cutoff_m": dcut, "evaluated_voxels": int(evaluated),
             "nonzero_voxels": int(np.count_nonzero(inner)), "build_s": time.perf_counter() - t0,
             "bytes": int(field.nbytes)}
    return field, stats


def safety_at_points(world, params: SafetyFieldParams, motion: Motion, points_m) -> np.ndarray:
    """The same field evaluated exactly at arbitrary points (no grid), for metrics.

    Uses the primitives' and terrain's signed distances and, for voxel maps, the
    distance to the nearest blocked voxel box; cheap for a path's samples and it
    allocates nothing of the grid's size.
    """
    P = np.atleast_2d(np.asarray(points_m, dtype=np.float64))
    sigma = local_sigma(params, motion, P[:, 0], P[:, 1], P[:, 2])
    A = params.amplitude
    out = np.zeros(len(P))
    sources = _field_sources(world)
    dists = [ob.signed_distance(P[:, 0], P[:, 1], P[:, 2]) for ob in sources]
    if world.voxel_map is not None and world.voxel_map.blocked.any():
        dists.append(world._voxel_clearance(P))
    for d in dists:
        if params.form == "centre":
            raise ValueError("safety_at_points supports the surface form only")
        e = gaussian(d, sigma, A)
        e[e < params.cutoff * A] = 0.0
        out = out + e if params.combine == "sum" else np.maximum(out, e)
    return out


def cell_bounds(world, params: SafetyFieldParams, motion: Motion, origin_m, cell_m, shape) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the field over each cell of a coarse grid (float32 arrays of ``shape``).

    Cell ``(i, j, k)`` is the box ``origin + [i, i+1) * cell`` (clipped to the world by the caller).
    The surface-form field is a sum (or max) of ``g(d) = A exp(-d^2 / 2 sigma'^2)`` of each source's
    distance ``d``; a distance moves by at most the cell's half-diagonal ``r`` inside a cell, so
    ``g(d_centre + r)`` bounds a source's share from below (zero under the cut-off, as in the field)
    and ``g(d_centre - r)`` from above.  A voxel map's share is bounded by 0 and ``A``.  The centre
    form gets the trivial bounds 0 and the sum of amplitudes.
    """
    origin = np.asarray(origin_m, dtype=np.float64)
    cell = np.asarray(cell_m, dtype=np.float64)
    shape = tuple(int(n) for n in shape)
    sig_lo, sig_hi = sigma_bounds(params, motion)  # the field grows with sigma' at every distance
    dcut = cutoff_distance(params, sig_hi)
    A = params.amplitude
    floor = params.cutoff * A
    r = 0.5 * float(np.linalg.norm(cell))
    lo_e = np.zeros(shape, dtype=np.float32)
    hi_e = np.zeros(shape, dtype=np.float32)
    sources = _field_sources(world)
    if params.form != "surface":
        hi_e += np.float32(A * (len(sources) + (world.voxel_map is not None)))
        return lo_e, hi_e
    for ob in sources:
        a, b = ob.aabb()
        i0 = np.clip(np.floor((a - dcut - r - origin) / cell).astype(np.int64), 0, shape)
        i1 = np.clip(np.ceil((b + dcut + r - origin) / cell).astype(np.int64) + 1, 0, shape)
        if np.any(i1 <= i0):
            continue
        c = [origin[ax] + (np.arange(i0[ax], i1[ax]) + 0.5) * cell[ax] for ax in range(3)]
        d = ob.signed_distance(c[0][:, None, None], c[1][None, :, None], c[2][None, None, :])
        d = np.broadcast_to(d, (len(c[0]), len(c[1]), len(c[2])))
        emin = gaussian(d + r, sig_lo, A)
        emin[emin < floor] = 0.0
        emax = gaussian(d - r, sig_hi, A)
        box = tuple(slice(i0[ax], i1[ax]) for ax in range(3))
        if params.combine == "sum":
            lo_e[box] += emin.astype(np.float32)
            hi_e[box] += emax.astype(np.float32)
        else:
            np.maximum(lo_e[box], emin.astype(np.float32), out=lo_e[box])
            np.maximum(hi_e[box], emax.astype(np.float32), out=hi_e[box])
    if world.voxel_map is not None:
        hi_e = hi_e + np.float32(A) if params.combine == "sum" else np.maximum(hi_e, np.float32(A))
    return lo_e, hi_e


class SafetyField:
    """A unit-amplitude safety field in a world's blocks, filled where a search looks.

    For a dense world the whole padded field is built at once (the one-block
    layout).  For a sparse world a block's values are computed the first time a
    search, a pruning pass or a lookup needs them (with its 26 neighbours, one numpy
    pass): blocks no source's cut-off box reaches are zero without evaluation.

    Attributes
    ----------
    params : SafetyFieldParams
        The parameters (amplitude 1).
    motion : Motion
    sigma_eff_m, cutoff_m : float
        sigma' of eq. 19 and the distance beyond which the field is zero (metres).
    build_s : float
        Seconds the eager part took (the whole field for a dense world; the block
        fills are timed in ``stats["fill_s"]`` and counted by the search that caused them).
    stats : dict
        Evaluated and non-zero voxel counts, filled blocks, bytes.

    E / A is 1 at an obstacle surface (and inside), falling with the distance; every
    planner scales it by its own amplitude (sum and max are linear in A).
    """

    def __init__(self, world, params: SafetyFieldParams, motion: Motion):
        self.world = world
        self.params = params
        self.motion = motion
        self.sigma_eff_m = dynamic_sigma(params, motion)
        self.sigma_max_m = sigma_bounds(params, motion)[1]
        self.cutoff_m = cutoff_distance(params, self.sigma_max_m)
        occ = world.occupancy
        self._occ = occ
        self._known = list(world.obstacles)  # the obstacles the values were computed from (invalidate_box)
        self._dense: np.ndarray | None = None
        self.stats: dict = {"fill_s": 0.0, "filled_blocks": 0, "evaluated_voxels": 0}
        t0 = time.perf_counter()
        if occ.nblocks == (1, 1, 1):
            values, st = build_safety_field(world, params, motion)
            self._dense = values
            self._view = dense_field_view(values)
            self.stats.update({k: v for k, v in st.items() if k not in ("sigma_eff_m", "cutoff_m", "build_s")})
            self.stats["nonzero_voxels"] = st["nonzero_voxels"]
        else:
            self._sources = _field_sources(world)
            if world.voxel_map is not None:
                raise ValueError("a voxel-map world is stored dense")
            self._ranges = []
            for ob in self._sources:
                lo, hi = ob.aabb()
                self._ranges.append(voxel_range(world.grid, lo - self.cutoff_m, hi + self.cutoff_m))
            n_blocks = int(np.prod(occ.nblocks))
            self._slot = np.full(n_blocks, FIELD_UNFILLED, dtype=np.int32)
            self._data = np.zeros(0, dtype=np.float32)
            self._used = 0
            self._free = np.zeros(0, dtype=np.int32)  # slots released by invalidate_box, reused first
            self._view = FieldView(self._slot, self._data, need_array())
        self.build_s = time.perf_counter() - t0

    # ------------------------------------------------------------ access
    def view(self) -> FieldView:
        """The numba-passable :class:`~ftastar.world.validity.FieldView` (refetch after a fill)."""
        return self._view

    @property
    def bytes(self) -> int:
        """Bytes the field holds."""
        if self._dense is not None:
            return int(self._dense.nbytes)
        return int(self._slot.nbytes + self._used * int(np.prod(self._occ.block)) * 4)

    @property
    def values(self) -> np.ndarray:
        """The whole field as a padded float32 array (built on first use for a sparse world)."""
        if self._dense is None:
            from ..world.grid import check_memory_bytes

            check_memory_bytes(4 * self.world.grid.n_padded, "world", "a dense copy of the safety field")
            self._dense, _ = build_safety_field(self.world, self.params, self.motion)
        return self._dense

    def at(self, world, points_m) -> np.ndarray:
        """The field's value in the voxel of each point (outside the world: 0)."""
        g = world.grid
        ijk = np.atleast_2d(g.world_to_voxel(np.atleast_2d(points_m)))
        inside = g.index_in_bounds(ijk)
        out = np.zeros(len(ijk), dtype=np.float32)
        if self._dense is not None and self._occ.nblocks == (1, 1, 1):
            out[inside] = self._dense.reshape(-1)[g.padded_flat_index(ijk[inside])]
            return out
        if not inside.any():
            return out
        e = np.asarray(self._occ.block, dtype=np.int64)
        t = ijk[inside] + 1
        bids = np.ravel_multi_index(tuple((t // e).T), self._occ.nblocks)
        loc = np.ravel_multi_index(tuple((t % e).T), tuple(int(v) for v in e))
        self.fill_blocks(np.unique(bids))
        s = self._slot[bids].astype(np.int64)
        vals = np.zeros(len(bids), dtype=np.float32)
        has = s >= 0
        vals[has] = self._data[s[has] * int(e.prod()) + loc[has]]
        out[inside] = vals
        return out

    # ------------------------------------------------------------ filling
    def fill_blocks(self, block_ids) -> None:
        """Compute the given blocks (and their unfilled neighbours) exactly as the dense field would."""
        if self._dense is not None and self._occ.nblocks == (1, 1, 1):
            return
        t0 = time.perf_counter()
        occ = self._occ
        nb = np.asarray(occ.nblocks, dtype=np.int64)
        e = int(occ.block[0])
        ids = np.atleast_1d(np.asarray(block_ids, dtype=np.int64))
        ids = ids[(self._slot[ids] == FIELD_UNFILLED) | (self._slot[ids] == FIELD_REQUESTED)]
        coords = np.stack(np.unravel_index(ids, tuple(nb)), axis=-1).astype(np.int64)
        if len(ids) <= 4:
            # a search stepping into a block: the block and its 26 neighbours, where it goes next
            for c in coords:
                self._fill_box(np.maximum(c - 1, 0), np.minimum(c + 2, nb), e)
        else:
            # a pass that asked for many blocks (pruning): one box per 4^3 cell that holds a request
            for cell in np.unique(coords // 4, axis=0):
                lo_b = cell * 4
                self._fill_box(lo_b, np.minimum(lo_b + 4, nb), e)
        self.stats["fill_s"] += time.perf_counter() - t0
        self._view = FieldView(self._slot, self._data, self._view.need)

    def _fill_box(self, lo_b: np.ndarray, hi_b: np.ndarray, e: int) -> None:
        """Fill the unfilled blocks of the block box ``lo_b .. hi_b - 1``."""
        grid = self.world.grid
        nb = self._occ.nblocks
        n = hi_b - lo_b
        sub = self._slot.reshape(nb)[lo_b[0]:hi_b[0], lo_b[1]:hi_b[1], lo_b[2]:hi_b[2]]
        todo = (sub == FIELD_UNFILLED) | (sub == FIELD_REQUESTED)
        if not todo.any():
            return
        # voxel window of the box (tiled t -> voxel t - 1), clipped to the grid
        w_lo = np.maximum(lo_b * e - 1, 0)
        w_hi = np.minimum(hi_b * e - 1, np.asarray(grid.shape, dtype=np.int64))
        srcs = [ob for ob, (rlo, rhi) in zip(self._sources, self._ranges)
                if np.all(np.minimum(rhi, w_hi) > np.maximum(rlo, w_lo))]
        if not srcs or np.any(w_hi <= w_lo):
            sub[todo] = FIELD_ZERO
            return
        win = np.zeros(tuple(w_hi - w_lo), dtype=np.float32)
        self.stats["evaluated_voxels"] += _accumulate_window(self.world, self.params, self.sigma_eff_m, self.cutoff_m,
                                                             win, (w_lo, w_hi), srcs, self.motion)
        # place the window in the block box's tiled frame and cut it into blocks
        box = np.zeros(tuple(n * e), dtype=np.float32)
        o = w_lo + 1 - lo_b * e
        box[o[0]:o[0] + win.shape[0], o[1]:o[1] + win.shape[1], o[2]:o[2] + win.shape[2]] = win
        blocks = box.reshape(n[0], e, n[1], e, n[2], e).transpose(0, 2, 4, 1, 3, 5).reshape(int(n.prod()), -1)
        flat_todo = todo.reshape(-1)
        nonzero = blocks.any(axis=1)
        store = flat_todo & nonzero
        zero = flat_todo & ~nonzero
        sub_flat = np.arange(int(n.prod())).reshape(tuple(n))
        idx = np.stack(np.unravel_index(sub_flat.reshape(-1), tuple(n)), axis=-1) + lo_b
        bids = np.ravel_multi_index(tuple(idx.T), nb)
        self._slot[bids[zero]] = FIELD_ZERO
        k = int(store.sum())
        if k:
            self.store_blocks(bids[store], blocks[store])
            self.stats["filled_blocks"] += k

    def invalidate_box(self, lo_vox, hi_vox) -> int:
        """After the world's obstacles changed: bring the field over the voxel box ``lo .. hi - 1`` up to date.

        The hook of :func:`ftastar.world.update.apply_map_change`; see
        :func:`ftastar.fields.field_update.invalidate_box`.  Returns the blocks updated or reset.
        """
        from .field_update import invalidate_box

        return invalidate_box(self, lo_vox, hi_vox, _accumulate_window, _field_sources)

    def store_blocks(self, bids: np.ndarray, blocks: np.ndarray) -> None:
        """Give blocks ``bids`` (not stored yet) slots, freed ones first, and copy ``blocks`` (k, e^3) into them."""
        k = len(bids)
        bv = blocks.shape[1]
        reuse = self._free[:k]
        self._free = self._free[len(reuse):]
        k_new = k - len(reuse)
        need = (self._used + k_new) * bv
        if need > len(self._data):
            grown = np.zeros(max(need, 2 * len(self._data)), dtype=np.float32)
            grown[: self._used * bv] = self._data[: self._used * bv]
            self._data = grown
        slots = np.concatenate([reuse, np.arange(self._used, self._used + k_new, dtype=np.int32)])
        self._data.reshape(-1, bv)[slots] = blocks
        self._slot[bids] = slots
        self._used += k_new

    def fill_all(self) -> None:
        """Fill every block (e.g. before a pass that reads the whole field)."""
        if self._dense is not None and self._occ.nblocks == (1, 1, 1):
            return
        nb = np.asarray(self._occ.nblocks, dtype=np.int64)
        step = 8
        for x in range(0, nb[0], step):
            for y in range(0, nb[1], step):
                for z in range(0, nb[2], step):
                    lo = np.array([x, y, z])
                    self._fill_box(lo, np.minimum(lo + step, nb), int(self._occ.block[0]))
        self._view = FieldView(self._slot, self._data, self._view.need)


def with_field_blocks(field: SafetyField, fn, *args):
    """Call a compiled reader ``fn(view, *args)`` until it needs no unfilled block; its result.

    A compiled reader of a :class:`~ftastar.world.validity.FieldView` reads 0 at an
    unfilled block and records it in ``view.need``: fill them all and call again (a
    pass that reads many blocks restarts a few times, not once per block).
    """
    while True:
        view = field.view()
        view.need[0] = 0
        out = fn(view, *args)
        if view.need[0] == 0:
            return out
        field.fill_blocks(needed_blocks(view))


def safety_field(world, params: SafetyFieldParams, motion: Motion) -> SafetyField:
    """The unit-amplitude safety field of ``world`` for ``motion``, from the world's cache.

    The world keeps the last field it built (``world.caches.safety_field``): a second
    request with the same parameters and motion costs nothing and sees the blocks
    filled so far; another one replaces it.  ``params.amplitude`` must be 1:
    amplitudes are the planners' scale factors, not part of the field.
    """
    from dataclasses import replace

    if params.amplitude != 1.0:
        params = replace(params, amplitude=1.0)
    cached = world.caches.safety_field
    if isinstance(cached, SafetyField) and cached.params == params and cached.motion == motion:
        return cached
    world.caches.safety_field = None  # free the old one before building the new one
    f = SafetyField(world, params, motion)
    world.caches.safety_field = f
    return f
