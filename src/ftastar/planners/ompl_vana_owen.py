"""Points on OMPL's Vana-Owen curves, exactly, and a motion validator that checks those points.

OMPL 2.0.1's ``VanaOwenStateSpace.interpolate(a, b, t)`` puts the altitude and pitch at the
fraction ``t`` of the vertical (s, z) Dubins path and the horizontal position at the same
fraction ``t`` of the *horizontal* path.  The two fractions differ wherever the pitch
changes (the vertical path is longer than the horizontal one on its climbs), so OMPL's
points lie off the curve it plans: the vertical profile is squeezed, its measured
curvature exceeds 1/rho (up to ~1.6/rho on paper-6) and the points stray from the curve
(up to ~1.5 m on long motions).  OMPL's own ``VanaOwenMotionValidator`` checks those
points, so a motion it accepts can still clip an obstacle on the real curve.

On the real curve the vertical arc length l has travelled the horizontal distance s of
the (s, z) path.  :func:`motion_samples` rebuilds both pieces the way OMPL's solver
composed them (``VanaOwenPathType``: horizontal radius, vertical radius, an initial turn
``phi_`` or ``numTurns_`` full circles, then a horizontal Dubins path) with OMPL's 2D
``DubinsStateSpace``, samples the (s, z) path every <= ``step_m`` of its length, and puts
each point at horizontal distance s along the horizontal path.  Its end is compared with
the target state; if the rebuild does not land there (a case this module does not know),
it falls back to OMPL's own ``interpolate``, corrected by integrating ``cos(pitch)``
along the vertical path (exact up to the trapezoid rule; 2 OMPL calls per point).

:class:`ExactVanaOwenValidator` is a Python ``ob.MotionValidator`` whose ``checkMotion``
refuses curves whose pitch leaves the limit (OMPL's solver can return vertical loops) and
runs our exact supercover traversal (``world.validity.segments_free``) between the
consecutive points of :func:`motion_samples` -- the points the planner returns -- so what
OMPL accepts is what we return.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from ..world.validity import segments_free
from .ompl_common import HAVE_OMPL, ob

TWO_PI = 2.0 * math.pi
#: how far the rebuilt curve may end from the target state before the fallback is used, metres
END_TOL_M = 1e-4


def _turn(x: float, y: float, yaw: float, radius: float, angle: np.ndarray) -> np.ndarray:
    """(x, y, yaw) after turning by ``angle`` (rad, > 0 left) on a circle of ``radius`` from a pose."""
    r = np.where(angle > 0, radius, -radius)
    phi = yaw + angle
    return np.stack([x + r * (np.sin(phi) - math.sin(yaw)), y + r * (-np.cos(phi) + math.cos(yaw)), phi], axis=-1)


def _se2(space: Any, x: float, y: float, yaw: float) -> Any:
    s = space.allocState()
    s.setXY(float(x), float(y))
    s.setYaw(float(yaw))
    return s


def _dubins_points(space: Any, a: Any, b: Any, frac: np.ndarray) -> np.ndarray:
    """(x, y, yaw) at fractions of the shortest 2D Dubins path a -> b of ``space``."""
    out = np.empty((len(frac), 3))
    tmp = space.allocState()
    for k, f in enumerate(frac):
        space.interpolate(a, b, float(min(max(f, 0.0), 1.0)), tmp)
        out[k] = (tmp.getX(), tmp.getY(), tmp.getYaw())
    return out


def _rebuilt(path: Any, a: tuple, b: tuple, n: int) -> np.ndarray | None:
    """(n + 1, 5) x, y, z, yaw, pitch at t = k / n of the (s, z) path, from the path's pieces."""
    R, Rv = float(path.horizontalRadius_), float(path.verticalRadius_)
    phi, turns = float(path.phi_), int(path.numTurns_)
    xy = ob.DubinsStateSpace(R)
    x0, y0, z0, yaw0, p0 = a
    x1, y1, z1, yaw1, p1 = b
    goal = _se2(xy, x1, y1, yaw1)
    if phi != 0.0:  # medium altitude: a turn of phi, then a Dubins path
        zi = _turn(x0, y0, yaw0, R, np.array([phi]))[0]
        first = abs(phi) * R
        dub_from = _se2(xy, *zi)
        s_end = xy.distance(dub_from, goal) + phi * R  # OMPL's (s, z) end: (length + phi) * R, phi signed
    else:  # low altitude (turns == 0) or high altitude (full circles first)
        first = TWO_PI * R * turns
        dub_from = _se2(xy, x0, y0, yaw0)
        s_end = xy.distance(dub_from, goal) + first
    dub_len = xy.distance(dub_from, goal)
    horiz = first + dub_len
    t = np.linspace(0.0, 1.0, n + 1)
    if Rv > 0 and math.isfinite(Rv):
        sz = ob.DubinsStateSpace(Rv)
        vert = _dubins_points(sz, _se2(sz, 0.0, z0, p0), _se2(sz, s_end, z1, p1), t)  # (s, z, pitch)
    else:  # level flight (OMPL's sentinel vertical radius 0)
        vert = np.stack([t * s_end, np.full_like(t, z0), np.full_like(t, p0)], axis=-1)
    if not s_end > 0:
        return None
    arc = np.clip(vert[:, 0] / s_end, 0.0, 1.0) * horiz
    pos = np.empty((n + 1, 3))
    on_turn = arc <= first
    if on_turn.any():
        ang = arc[on_turn] / R
        pos[on_turn] = _turn(x0, y0, yaw0, R, ang if phi >= 0 else -ang)
    if (~on_turn).any():
        frac = (arc[~on_turn] - first) / dub_len if dub_len > 0 else np.ones(int((~on_turn).sum()))
        pos[~on_turn] = _dubins_points(xy, dub_from, goal, frac)
    out = np.column_stack([pos[:, 0], pos[:, 1], vert[:, 1], pos[:, 2], vert[:, 2]])
    if (math.dist(out[-1, :3], (x1, y1, z1)) > END_TOL_M or math.dist(out[0, :3], (x0, y0, z0)) > END_TOL_M):
        return None
    out[0], out[-1] = a, b
    return out


def _corrected(space: Any, sa: Any, sb: Any, n: int) -> np.ndarray:
    """The fallback: OMPL's interpolate for z and pitch, x, y and yaw at the integrated horizontal fraction."""
    tmp = space.allocState()
    t = np.linspace(0.0, 1.0, n + 1)
    vert = np.empty((n + 1, 5))
    for k in range(n + 1):
        space.interpolate(sa, sb, float(t[k]), tmp)
        vert[k] = (tmp[0], tmp[1], tmp[2], tmp.getYaw(), tmp.getPitch())
    c = np.cos(vert[:, 4])
    s = np.r_[0.0, np.cumsum(0.5 * (c[1:] + c[:-1]))]
    u = s / s[-1] if s[-1] > 0 else t
    out = vert.copy()
    for k in range(1, n):
        space.interpolate(sa, sb, float(u[k]), tmp)
        out[k, 0], out[k, 1], out[k, 3] = tmp[0], tmp[1], tmp.getYaw()
    return out


def state_tuple(s: Any) -> tuple[float, float, float, float, float]:
    """(x, y, z, yaw, pitch) of a Vana-Owen state."""
    return (float(s[0]), float(s[1]), float(s[2]), float(s.getYaw()), float(s.getPitch()))


def motion_samples(space: Any, sa: Any, sb: Any, step_m: float) -> tuple[np.ndarray, str]:
    """Points every <= ``step_m`` (arc length) on the Vana-Owen curve from state ``sa`` to ``sb``.

    Returns
    -------
    samples : (n + 1, 5) float
        x, y, z (metres), yaw, pitch (rad), both end states included; a pair OMPL
        cannot connect gives the two end states only.
    kind : {"rebuilt", "fallback", "none"}
        Rebuilt from the curve's pieces, OMPL's corrected interpolation, or no curve.
    """
    a, b = state_tuple(sa), state_tuple(sb)
    path = space.getPath(sa, sb)
    if path is None:
        return np.array([a, b]), "none"
    n = max(1, int(math.ceil(float(path.length()) / step_m)))
    out = _rebuilt(path, a, b, n)
    if out is not None:
        return out, "rebuilt"
    return _corrected(space, sa, sb, n), "fallback"


def curve_samples(space: Any, states: list[Any], step_m: float) -> tuple[np.ndarray, dict]:
    """:func:`motion_samples` through consecutive states (shared end states once).

    Returns
    -------
    samples : (M, 5) float
    info : dict
        ``stray_m``: the largest distance between OMPL's own interpolated point and the
        curve's at the same parameter; ``fallback_motions``: motions not rebuilt.
    """
    rows = [np.array([state_tuple(states[0])])]
    stray, fallback = 0.0, 0
    tmp = space.allocState()
    for sa, sb in itertools.pairwise(states):
        S, kind = motion_samples(space, sa, sb, step_m)
        fallback += kind != "rebuilt"
        for k in range(1, len(S) - 1):
            space.interpolate(sa, sb, k / (len(S) - 1), tmp)
            stray = max(stray, math.dist((tmp[0], tmp[1], tmp[2]), S[k, :3]))
        rows.append(S[1:])
    return np.vstack(rows), {"stray_m": stray, "fallback_motions": fallback}


if HAVE_OMPL:

    class ExactVanaOwenValidator(ob.MotionValidator):
        """checkMotion: the curve's pitch within the limit, and our exact traversal between its points.

        The points are those of :func:`motion_samples` every <= ``step_m``.  OMPL's solver
        bounds the pitch of the vertical path's first arc only: its last arc can swing
        through the vertical (a loop in the (s, z) plane, pitch up to +-pi), a curve no
        vehicle flies; such motions are refused (counted in ``pitch_refusals``).
        """

        def __init__(self, si: Any, space: Any, world: Any, step_m: float, max_pitch_rad: float):
            super().__init__(si)
            self._space = space
            self._occ = world.occupancy
            self._step = float(step_m)
            self._pmax = float(max_pitch_rad) * (1.0 + 1e-9) + 1e-12
            self.calls = 0
            self.fallbacks = 0
            self.pitch_refusals = 0

        def checkMotion(self, s1: Any, s2: Any) -> bool:
            self.calls += 1
            S, kind = motion_samples(self._space, s1, s2, self._step)
            if kind == "none":
                return False
            self.fallbacks += kind == "fallback"
            if np.abs(S[:, 4]).max() > self._pmax:
                self.pitch_refusals += 1
                return False
            P = np.ascontiguousarray(S[:, :3])
            return bool(segments_free(self._occ, P[:-1], P[1:]).all())


__all__ = ["END_TOL_M", "ExactVanaOwenValidator", "curve_samples", "motion_samples", "state_tuple"]
