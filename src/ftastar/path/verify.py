"""Independent flyability check of a sampled path: collision-free, curvature and pitch within the vehicle's limits.

:func:`check_flyable` re-checks a returned path without trusting the planner that
made it:

* **collision** -- the polyline through the samples is re-sampled every
  ``<= step_m`` (its vertices and both endpoints included) and every point is
  looked up in the *inflated* occupancy with the point test
  :func:`ftastar.world.validity.points_free` (outside the grid = blocked).  The
  planners check edges with the supercover traversal
  (:func:`~ftastar.world.validity.segment_free`); this is a different test of
  the same obstacles, so a bug in one does not hide in the other.  A point test
  at ``step_m`` can step over a corner that the segment clips by less than
  ``step_m``; with the default 0.1 m against >= 0.5 m voxels that is a sliver,
  not a missed obstacle.
* **curvature** -- the 3D (Menger) curvature of the circle through each three
  consecutive samples (:func:`ftastar.path.dubins3d.measure.menger_curvature`).
  It is exact on a circle at any spacing; on a helix of curvature kappa sampled
  every ``ds`` it *under*-estimates by a relative ``~(kappa ds)^2 / 72`` (1e-4
  for a 5 m radius at 0.5 m, measured in ``tests/test_verify.py``); three
  samples straddling the joint of an arc and a straight or of two arcs of a
  C¹ curve measure at most the larger curvature.  So the measurement of a
  well-sampled flyable curve never exceeds its true maximum by more than
  rounding, and ``tol`` (default 2 %) only absorbs rounding and the
  curvature-limit round-off of the curve generators (OMPL's Vana-Owen solver
  accepts climbs to 1e-4 m).  Samples closer than 0.1 mm to their predecessor
  are merged first: three points 1e-9 m apart turn rounding noise into
  huge curvature.
* **pitch** -- the largest ``|atan2(dz, horizontal)|`` of the (merged) chords.
  A chord of a constant-pitch helix over-estimates its pitch by a relative
  ``~(kappa_h ds)^2 / 24`` (below 1e-3 at 0.5 m for radii >= 5 m), well inside
  ``tol``; a chord of a vertical arc measures the mean pitch over the chord,
  never more than the maximum.

A kink (a polyline corner, a zigzag) has Menger curvature ``2 sin(angle) / |c|``
-- large for any visible corner at sub-metre spacing -- so an unsmoothed grid
path fails the curvature test, as it should.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..formatting import fmt_point
from ..world.validity import points_free
from .dubins3d.measure import menger_curvature
from .polyline import resample_polyline

#: samples closer than this to the previous kept one are merged before measuring curvature and pitch, metres
MERGE_M = 1e-4


@dataclass
class FlyabilityCheck:
    """The verdict of :func:`check_flyable` (SI units; angles in radians).

    Attributes
    ----------
    ok : bool
        ``collision_free and curvature_ok and pitch_ok``.
    collision_free : bool
        Every re-sampled point is in a free voxel of the inflated occupancy.
    first_collision_m : (x, y, z) or None
        The first blocked re-sampled point along the path, metres.
    max_curvature_1_m : float
        Largest 3D curvature measured on the samples, 1/m.
    max_pitch_rad : float
        Largest ``|flight-path angle|`` of the sample chords, rad.
    curvature_ok, pitch_ok : bool
        ``max_curvature_1_m <= (1 + tol) / turning_radius_m`` and
        ``max_pitch_rad <= (1 + tol) * max_pitch_rad`` (the limit).
    message : str
        ``""`` when ok, else one line saying what failed and where.
    """

    ok: bool
    collision_free: bool
    first_collision_m: tuple[float, float, float] | None
    max_curvature_1_m: float
    max_pitch_rad: float
    curvature_ok: bool
    pitch_ok: bool
    message: str


def _merged(P: np.ndarray) -> np.ndarray:
    """The samples without those closer than :data:`MERGE_M` to their predecessor (the last sample kept)."""
    keep = np.r_[True, np.linalg.norm(np.diff(P, axis=0), axis=1) >= MERGE_M]
    if not keep[-1]:  # the true endpoint replaces the last kept sample (the first one stays)
        last = int(np.flatnonzero(keep)[-1])
        if last > 0:
            keep[last] = False
            keep[-1] = True
    return P[keep]


def check_flyable(world, samples_m, turning_radius_m: float, max_pitch_rad: float, *, step_m: float = 0.1,
                  tol: float = 0.02) -> FlyabilityCheck:
    """Check a sampled path against the inflated world and the vehicle's curvature and pitch limits.

    Parameters
    ----------
    world : World
        The world whose inflated occupancy (``world.occupancy``) the path must avoid.
    samples_m : array_like, shape (N, >=3)
        Positions along the path, metres (extra columns such as heading are ignored).
        The curve is judged by these samples: sample a curve every <= 0.5 m.
    turning_radius_m : float
        Minimum turning radius rho, metres (> 0): curvature must stay <= 1 / rho.
    max_pitch_rad : float
        Climb/dive limit, radians, in (0, pi/2].
    step_m : float
        Spacing of the collision re-sampling, metres (> 0).
    tol : float
        Relative tolerance of the curvature and pitch limits (>= 0); see the module
        docstring for why 2 % is ample for curves sampled every 0.5 m.

    Returns
    -------
    FlyabilityCheck
    """
    P = np.asarray(samples_m, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] < 3 or len(P) < 1:
        raise InputError("samples_m", f"expected an (N, 3) array of positions with N >= 1, got shape {P.shape}")
    P = np.ascontiguousarray(P[:, :3])
    if not np.isfinite(P).all():
        raise InputError("samples_m", "positions must be finite (found NaN or inf)")
    if not (turning_radius_m > 0 and math.isfinite(turning_radius_m)):
        raise InputError("turning_radius_m", f"must be a finite number > 0, got {turning_radius_m!r}")
    if not (0 < max_pitch_rad <= math.pi / 2):
        raise InputError("max_pitch_rad", f"must be in (0, pi/2], got {max_pitch_rad!r}")
    if not step_m > 0:
        raise InputError("step_m", f"must be > 0, got {step_m!r}")
    if not tol >= 0:
        raise InputError("tol", f"must be >= 0, got {tol!r}")

    dense = resample_polyline(P, step_m) if len(P) >= 2 else P
    free = points_free(world.occupancy, np.ascontiguousarray(dense))
    collision_free = bool(free.all())
    first: tuple[float, float, float] | None = None
    if not collision_free:
        hit = dense[int(np.argmin(free))]
        first = (float(hit[0]), float(hit[1]), float(hit[2]))

    M = _merged(P)
    kmax, kat = 0.0, M[0]
    if len(M) >= 3:
        k = menger_curvature(M)
        i = int(np.argmax(k))
        kmax, kat = float(k[i]), M[i + 1]
    pmax, pat = 0.0, M[0]
    if len(M) >= 2:
        d = np.diff(M, axis=0)
        pitch = np.arctan2(np.abs(d[:, 2]), np.hypot(d[:, 0], d[:, 1]))
        i = int(np.argmax(pitch))
        pmax, pat = float(pitch[i]), M[i]
    curvature_ok = kmax <= (1.0 + tol) / turning_radius_m
    pitch_ok = pmax <= (1.0 + tol) * max_pitch_rad

    problems = []
    if first is not None:
        problems.append(f"collision at {fmt_point(np.round(first, 3))} m (inflated occupancy)")
    if not curvature_ok:
        problems.append(f"curvature {kmax:.4g} 1/m > 1/{turning_radius_m:g} m = {1.0 / turning_radius_m:.4g} 1/m "
                        f"(tol {tol:g}) at {fmt_point(np.round(kat, 3))} m")
    if not pitch_ok:
        problems.append(f"pitch {math.degrees(pmax):.2f} deg > limit {math.degrees(max_pitch_rad):.2f} deg "
                        f"(tol {tol:g}) at {fmt_point(np.round(pat, 3))} m")
    return FlyabilityCheck(ok=collision_free and curvature_ok and pitch_ok, collision_free=collision_free,
                           first_collision_m=first, max_curvature_1_m=kmax, max_pitch_rad=pmax,
                           curvature_ok=curvature_ok, pitch_ok=pitch_ok, message="; ".join(problems))
