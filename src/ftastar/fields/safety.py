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

import numpy as np

from ..world.grid import VoxelGrid
from ..world.obstacles import iter_blocks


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
        Environmental force tau_E in the world frame (N), e.g. a current's drag; zero
        without one.
    """

    speed_m_s: float
    accel_m_s2: float = 0.0
    thrust_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    env_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)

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
    """Eq. 19: the radius of influence grown by speed, acceleration and force (metres)."""
    return params.sigma_m * (1.0 + params.k_v * abs(motion.speed_m_s) + params.k_a * abs(motion.accel_m_s2)
                             + params.k_tau * motion.force_norm_n)


def cutoff_distance(params: SafetyFieldParams, sigma_eff_m: float) -> float:
    """Distance from the surface beyond which the field is below ``cutoff * A`` (metres)."""
    return sigma_eff_m * math.sqrt(2.0 * math.log(1.0 / params.cutoff))


def gaussian(d_m, sigma_m: float, amplitude: float) -> np.ndarray:
    """``A exp(-d^2 / (2 sigma^2))`` for distances ``d`` (clipped at 0 inside)."""
    d = np.maximum(d_m, 0.0)
    return amplitude * np.exp(-(d * d) / (2.0 * sigma_m * sigma_m))


def build_safety_field(world, params: SafetyFieldParams, motion: Motion) -> tuple[np.ndarray, dict]:
    """The safety potential on the padded grid (float32) and build statistics.

    Only voxels within the cutoff distance of an obstacle are evaluated, block by
    block (numpy over x slabs); the voxel-map part uses scipy's exact Euclidean
    distance transform.
    """
    t0 = time.perf_counter()
    grid: VoxelGrid = world.grid
    sigma = dynamic_sigma(params, motion)
    dcut = cutoff_distance(params, sigma)
    A = params.amplitude
    floor = np.float32(params.cutoff * A)
    field = grid.new_padded(np.float32, 0.0)
    inner = VoxelGrid.interior(field)
    evaluated = 0

    def accumulate(sl, e):
        e = e.astype(np.float32)
        e[e < floor] = 0.0
        if params.combine == "sum":
            inner[sl] += e
        else:
            np.maximum(inner[sl], e, out=inner[sl])

    sources = list(world.obstacles)
    if world.terrain is not None:
        sources.append(world.terrain)
    for ob in sources:
        lo, hi = ob.aabb()
        for sl, xs, ys, zs in iter_blocks(grid, lo - dcut, hi + dcut):
            if params.form == "surface" or not hasattr(ob, "centre"):
                e = gaussian(ob.signed_distance(xs, ys, zs), sigma, A)
            else:
                c = ob.centre
                e = A * np.exp(-((xs - c[0]) ** 2 + (ys - c[1]) ** 2 + (zs - c[2]) ** 2) / (2 * sigma * sigma))
            evaluated += e.size
            accumulate(sl, e)
    if world.voxel_map is not None and world.voxel_map.blocked.any():
        from scipy.ndimage import distance_transform_edt

        d = distance_transform_edt(~world.voxel_map.blocked, sampling=grid.resolution)
        # centre-to-centre distance; the blocked voxel's face is half a voxel nearer
        d -= 0.5 * grid.resolution.min()
        accumulate((slice(None),) * 3, gaussian(d, sigma, A))
        evaluated += d.size
        del d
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
    sigma = dynamic_sigma(params, motion)
    A = params.amplitude
    out = np.zeros(len(P))
    sources = list(world.obstacles) + ([world.terrain] if world.terrain is not None else [])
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


@dataclass(frozen=True)
class SafetyField:
    """A unit-amplitude safety field on a world's padded grid, and how it was built.

    Attributes
    ----------
    values : ndarray, float32, the grid's padded shape
        E / A: 1 at an obstacle surface (and inside), falling with the distance.
        Every planner scales it by its own amplitude (sum and max are linear in A).
    params : SafetyFieldParams
        The parameters (amplitude 1).
    motion : Motion
    sigma_eff_m, cutoff_m : float
        sigma' of eq. 19 and the distance beyond which the field is zero (metres).
    build_s : float
        Seconds the build took (charged to every planner that uses the field, cached or not).
    stats : dict
        Evaluated and non-zero voxel counts, bytes.
    """

    values: np.ndarray
    params: SafetyFieldParams
    motion: Motion
    sigma_eff_m: float
    cutoff_m: float
    build_s: float
    stats: dict

    def at(self, world, points_m) -> np.ndarray:
        """The field's value in the voxel of each point (outside the world: the padding's 0)."""
        g = world.grid
        return self.values.reshape(-1)[g.padded_flat_index(g.world_to_voxel(np.atleast_2d(points_m)))]


def safety_field(world, params: SafetyFieldParams, motion: Motion) -> SafetyField:
    """The unit-amplitude safety field of ``world`` for ``motion``, from the world's cache.

    The world keeps the last field it built (``world.caches.safety_field``): a second
    request with the same parameters and motion costs nothing; another one replaces it
    (a field is 4 bytes a voxel).  ``params.amplitude`` must be 1: amplitudes are the
    planners' scale factors, not part of the field.
    """
    from dataclasses import replace

    if params.amplitude != 1.0:
        params = replace(params, amplitude=1.0)
    cached = world.caches.safety_field
    if isinstance(cached, SafetyField) and cached.params == params and cached.motion == motion:
        return cached
    world.caches.safety_field = None  # free the old one before building the new one
    values, st = build_safety_field(world, params, motion)
    f = SafetyField(values, params, motion, st["sigma_eff_m"], st["cutoff_m"], st["build_s"],
                    {k: v for k, v in st.items() if k not in ("sigma_eff_m", "cutoff_m", "build_s")})
    world.caches.safety_field = f
    return f
