"""Planar Dubins curves: shortest paths of bounded curvature between two poses.

A Dubins path joins two planar poses ``(x, y, heading)`` with a forward-only
curve whose curvature never exceeds ``1 / rho``.  Dubins (1957) showed the
shortest one is one of six *words* made of at most three pieces, each a left
turn (``L``), a right turn (``R``) or a straight line (``S``) at full
curvature: ``LSL, RSR, LSR, RSL, RLR, LRL``.  The six candidates are evaluated
in closed form (Shkel & Lumelsky 2001, LaValle 2006 sec. 15.3.1) and the
shortest feasible one is returned; with all six words one always exists.

Conventions
-----------
* Units: metres and radians.
* Heading is measured from the +x axis, counter-clockwise (standard maths
  convention in the x-y plane); ``L`` turns increase it, ``R`` turns decrease it.
* Signed curvature is ``+1/rho`` on ``L``, ``-1/rho`` on ``R`` and ``0`` on ``S``.
* ``segment_lengths`` are arc lengths in metres (not normalised angles).

See ``docs/dubins.md`` for the derivation and how it maps onto FT-A* eq. 28-35.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numba.extending import register_jitable

from ..numba_cache import key_cache_on_sources

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("dubins.py", "prune.py", "../world/validity.py"))

__all__ = [
    "WORDS",
    "DubinsPath",
    "advance_array",
    "dubins_length",
    "dubins_path",
    "dubins_shortest",
    "dubins_words",
    "word_domain_boundaries",
    "words_normalised_array",
    "wrap_angle",
]

TWO_PI = 2.0 * math.pi

#: The six Dubins words, in the order used by :func:`dubins_words`.
WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")

# Turn direction of each letter: +1 left (counter-clockwise), -1 right, 0 straight.
_LETTER_SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}
_WORD_SIGNS = {w: tuple(_LETTER_SIGN[c] for c in w) for w in WORDS}

# Normalised angles this close to 0 or 2*pi are rounding noise around 0 (a
# full extra loop is never part of a shortest word), so they are snapped to 0.
_ANGLE_SNAP = 1e-10
# Where two circles (nearly) touch, the tangent directions carry ~sqrt(eps)
# noise, so a wider band below 2*pi is snapped there (end-pose error <= 1e-7 rho).
_ANGLE_SNAP_TANGENT = 1e-7
# Slack on the feasibility tests of the tangent-circle words (rounding noise
# when the circles just touch).
_FEAS_EPS = 1e-10


@register_jitable
def wrap_angle(a):
    """Wrap an angle or an array of angles (rad) to ``[-pi, pi)`` (floored modulo).

    The one angle wrap of the project: plain Python on floats and numpy arrays,
    and usable inside numba-compiled code (``register_jitable``; the vehicle's
    guidance uses it as ``wrap_to_pi``).
    """
    return (a + math.pi) % TWO_PI - math.pi


@register_jitable
def mod2pi(a: float) -> float:
    r = a % TWO_PI  # floored: in [0, 2 pi]
    if r > TWO_PI - _ANGLE_SNAP or r < _ANGLE_SNAP:
        r = 0.0
    return r


@register_jitable
def _mod2pi_tol(a: float, below_2pi: float) -> float:
    """:func:`mod2pi` snapping angles within ``below_2pi`` under 2 pi to 0."""
    r = a % TWO_PI
    if r > TWO_PI - below_2pi or r < _ANGLE_SNAP:
        r = 0.0
    return r


def check_rho(rho: float) -> float:
    rho = float(rho)
    if not (rho > 0.0) or not math.isfinite(rho):
        raise ValueError(
            f"Dubins turning radius rho must be a finite number > 0 metres, got {rho!r}"
        )
    return rho


def _as_pose(q: Sequence[float], name: str) -> tuple[float, float, float]:
    try:
        x, y, th = (float(v) for v in q)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pose (x_m, y_m, heading_rad), got {q!r}") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
        raise ValueError(f"{name} must be finite, got {q!r}")
    return (x, y, th)


def normalised_frame(q0, q1, rho) -> tuple[float, float, float]:
    """(alpha, beta, d): headings relative to the q0->q1 chord and distance / rho."""
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    d = math.hypot(dx, dy) / rho
    # Chord direction is arbitrary when the points coincide; 0 keeps alpha = th0.
    theta = math.atan2(dy, dx) if d > 0.0 else 0.0
    return mod2pi(q0[2] - theta), mod2pi(q1[2] - theta), d


# NOTE: compiled into the numba kernels of dubins3d/kernels.py, whose cache is keyed
# on that file only: after editing words_core / mod2pi*, touch dubins3d/kernels.py.
@register_jitable
def words_core(alpha: float, beta: float, d: float):
    """Segment lengths / rho of the six words in the canonical frame (NaN = infeasible).

    Canonical frame: start at the origin with heading ``alpha``, goal at
    ``(d, 0)`` with heading ``beta`` and unit turning radius.  Each CSC word
    is a common tangent of two unit circles; each CCC word is a third unit
    circle touching both end circles, with the middle arc taking the long way
    round (> pi), the only CCC arc that can be optimal (Dubins 1957).
    Plain Python, also compiled into the numba 3D search (``register_jitable``).
    """
    nan = math.nan
    sa, ca = math.sin(alpha), math.cos(alpha)
    sb, cb = math.sin(beta), math.cos(beta)
    # Centre-to-centre vectors of the end circles (unit radius).  Working with
    # these components, not the expanded p^2 = 2 + d^2 - 2cos(a-b) + ..., keeps
    # full precision when d << 1 (the 3D search uses radii up to 1e4 rho).
    lx, ly = d + sa - sb, cb - ca  # left -> left circle
    rx, ry = d - sa + sb, ca - cb  # right -> right circle
    lrx, lry = d + sa + sb, -ca - cb  # left -> right circle
    rlx, rly = d - sa - sb, ca + cb  # right -> left circle

    # LSL: outer tangent of the two left circles, parallel to the centre line
    # (coincident circles: a single arc, the "tangent" is the start heading).
    th = math.atan2(ly, lx) if abs(lx) + abs(ly) > 1e-13 else alpha
    lsl = (mod2pi(th - alpha), math.hypot(lx, ly), mod2pi(beta - th))

    # RSR: outer tangent of the two right circles.
    th = math.atan2(ry, rx) if abs(rx) + abs(ry) > 1e-13 else alpha
    rsr = (mod2pi(alpha - th), math.hypot(rx, ry), mod2pi(th - beta))

    # Inner tangents need p^2 = D^2 - 4 >= 0, with D^2 - 4 = x^2 + y^2 - 4 and
    # y^2 - 4 = -(2 + ca + cb) * (2 sin^2(a/2) + 2 sin^2(b/2)) (no cancellation).
    u = 2.0 * (math.sin(0.5 * alpha) ** 2 + math.sin(0.5 * beta) ** 2)
    v = 2.0 + ca + cb

    # LSR: inner tangent, needs the circles not to overlap.
    p2 = lrx * lrx - u * v
    lsr = (nan, nan, nan)
    if p2 >= -_FEAS_EPS:
        p = math.sqrt(max(p2, 0.0))
        tol = _ANGLE_SNAP_TANGENT if p < 1e-6 else _ANGLE_SNAP
        th = math.atan2(lry, lrx) - math.atan2(-2.0, p)
        lsr = (_mod2pi_tol(th - alpha, tol), p, _mod2pi_tol(th - beta, tol))

    # RSL: inner tangent, mirror of LSR.
    p2 = rlx * rlx - u * v
    rsl = (nan, nan, nan)
    if p2 >= -_FEAS_EPS:
        p = math.sqrt(max(p2, 0.0))
        tol = _ANGLE_SNAP_TANGENT if p < 1e-6 else _ANGLE_SNAP
        th = math.atan2(rly, rlx) - math.atan2(2.0, p)
        rsl = (_mod2pi_tol(alpha - th, tol), p, _mod2pi_tol(beta - th, tol))

    # RLR: middle circle touches both right circles; cos(apex angle) = 1 - D^2/8.
    c = 1.0 - (rx * rx + ry * ry) / 8.0
    rlr = (nan, nan, nan)
    if abs(c) <= 1.0 + _FEAS_EPS:
        tol = _ANGLE_SNAP_TANGENT if abs(c) > 1.0 - 1e-12 else _ANGLE_SNAP
        p = mod2pi(TWO_PI - math.acos(min(1.0, max(-1.0, c))))
        t = _mod2pi_tol(alpha - math.atan2(ry, rx) + 0.5 * p, tol)
        rlr = (t, p, _mod2pi_tol(alpha - beta - t + p, tol))

    # LRL: mirror of RLR.
    c = 1.0 - (lx * lx + ly * ly) / 8.0
    lrl = (nan, nan, nan)
    if abs(c) <= 1.0 + _FEAS_EPS:
        tol = _ANGLE_SNAP_TANGENT if abs(c) > 1.0 - 1e-12 else _ANGLE_SNAP
        p = mod2pi(TWO_PI - math.acos(min(1.0, max(-1.0, c))))
        t = _mod2pi_tol(math.atan2(ly, lx) - alpha + 0.5 * p, tol)
        lrl = (t, p, _mod2pi_tol(beta - alpha - t + p, tol))
    return (lsl, rsr, lsr, rsl, rlr, lrl)


def words_normalised(alpha: float, beta: float, d: float) -> list[tuple[float, float, float] | None]:
    """:func:`words_core` with ``None`` for infeasible words."""
    return [None if w[0] != w[0] else w for w in words_core(alpha, beta, d)]


def _mod2pi_array(a: np.ndarray, below_2pi=_ANGLE_SNAP) -> np.ndarray:
    r = np.mod(a, TWO_PI)
    return np.where((r > TWO_PI - below_2pi) | (r < _ANGLE_SNAP), 0.0, r)


def words_normalised_array(alpha, beta, d) -> np.ndarray:
    """Vectorised :func:`words_normalised`; arguments broadcast against each other.

    Used by the 3D solver, which sweeps the horizontal turning radius ``R``
    (so ``d = D / R``) and the start heading of pre-turned paths.

    Parameters
    ----------
    alpha, beta : float or ndarray
        Start / goal heading relative to the chord, radians.
    d : float or ndarray
        Chord length divided by the turning radius.

    Returns
    -------
    ndarray, shape (6, *broadcast_shape, 3)
        Normalised segment lengths per word (order :data:`WORDS`), NaN where
        the word is infeasible.
    """
    alpha, beta, d = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (alpha, beta, d))
    )
    sa, ca = np.sin(alpha), np.cos(alpha)
    sb, cb = np.sin(beta), np.cos(beta)
    lx, ly = d + sa - sb, cb - ca
    rx, ry = d - sa + sb, ca - cb
    lrx, lry = d + sa + sb, -ca - cb
    rlx, rly = d - sa - sb, ca + cb
    out = np.empty((6, *d.shape, 3))

    th = np.where(np.abs(lx) + np.abs(ly) > 1e-13, np.arctan2(ly, lx), alpha)
    out[0] = np.stack([_mod2pi_array(th - alpha), np.hypot(lx, ly), _mod2pi_array(beta - th)], -1)

    th = np.where(np.abs(rx) + np.abs(ry) > 1e-13, np.arctan2(ry, rx), alpha)
    out[1] = np.stack([_mod2pi_array(alpha - th), np.hypot(rx, ry), _mod2pi_array(th - beta)], -1)

    u = 2.0 * (np.sin(0.5 * alpha) ** 2 + np.sin(0.5 * beta) ** 2)
    v = 2.0 + ca + cb
    p2 = lrx * lrx - u * v
    p = np.sqrt(np.maximum(p2, 0.0))
    tol = np.where(p < 1e-6, _ANGLE_SNAP_TANGENT, _ANGLE_SNAP)
    th = np.arctan2(lry, lrx) - np.arctan2(-2.0, p)
    w = np.stack([_mod2pi_array(th - alpha, tol), p, _mod2pi_array(th - beta, tol)], -1)
    out[2] = np.where((p2 >= -_FEAS_EPS)[..., None], w, np.nan)

    p2 = rlx * rlx - u * v
    p = np.sqrt(np.maximum(p2, 0.0))
    tol = np.where(p < 1e-6, _ANGLE_SNAP_TANGENT, _ANGLE_SNAP)
    th = np.arctan2(rly, rlx) - np.arctan2(2.0, p)
    w = np.stack([_mod2pi_array(alpha - th, tol), p, _mod2pi_array(beta - th, tol)], -1)
    out[3] = np.where((p2 >= -_FEAS_EPS)[..., None], w, np.nan)

    c = 1.0 - (rx * rx + ry * ry) / 8.0
    tol = np.where(np.abs(c) > 1.0 - 1e-12, _ANGLE_SNAP_TANGENT, _ANGLE_SNAP)
    p = _mod2pi_array(TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
    t = _mod2pi_array(alpha - np.arctan2(ry, rx) + 0.5 * p, tol)
    w = np.stack([t, p, _mod2pi_array(alpha - beta - t + p, tol)], -1)
    out[4] = np.where((np.abs(c) <= 1.0 + _FEAS_EPS)[..., None], w, np.nan)

    c = 1.0 - (lx * lx + ly * ly) / 8.0
    tol = np.where(np.abs(c) > 1.0 - 1e-12, _ANGLE_SNAP_TANGENT, _ANGLE_SNAP)
    p = _mod2pi_array(TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
    t = _mod2pi_array(np.arctan2(ly, lx) - alpha + 0.5 * p, tol)
    w = np.stack([t, p, _mod2pi_array(beta - alpha - t + p, tol)], -1)
    out[5] = np.where((np.abs(c) <= 1.0 + _FEAS_EPS)[..., None], w, np.nan)
    return out


def word_domain_boundaries(alpha: float, beta: float) -> list[float]:
    """Normalised distances ``d > 0`` where LSR, RSL, RLR or LRL start/stop existing.

    The feasibility tests of :func:`words_normalised` are quadratics in
    ``d``; their roots are where a word's length jumps to/from "infeasible",
    which the 3D radius search must not step over.
    """
    sa, sb = math.sin(alpha), math.sin(beta)
    cab = math.cos(alpha - beta)
    quads = [  # (b, c) of d^2 + b d + c = 0
        (2.0 * (sa + sb), 2.0 * cab - 2.0),  # LSR: p^2 = 0
        (-2.0 * (sa + sb), 2.0 * cab - 2.0),  # RSL
        (-2.0 * (sa - sb), 2.0 - 2.0 * cab),  # RLR: cos = +1
        (-2.0 * (sa - sb), -14.0 - 2.0 * cab),  # RLR: cos = -1
        (-2.0 * (sb - sa), 2.0 - 2.0 * cab),  # LRL: cos = +1
        (-2.0 * (sb - sa), -14.0 - 2.0 * cab),  # LRL: cos = -1
    ]
    roots = []
    for b, c in quads:
        disc = b * b - 4.0 * c
        if disc < 0.0:
            continue
        r = math.sqrt(disc)
        roots += [x for x in (0.5 * (-b - r), 0.5 * (-b + r)) if x > 0.0]
    return roots


def _advance(x: float, y: float, th: float, kappa: float, u: float) -> tuple[float, float, float]:
    """Pose after arc length ``u`` at constant signed curvature ``kappa``."""
    if kappa == 0.0:
        return x + u * math.cos(th), y + u * math.sin(th), th
    th1 = th + kappa * u
    return (
        x + (math.sin(th1) - math.sin(th)) / kappa,
        y - (math.cos(th1) - math.cos(th)) / kappa,
        th1,
    )


def advance_array(x0, y0, th0, kappa, u) -> np.ndarray:
    """Vectorised constant-curvature motion; all arguments broadcast.

    Returns an array ``(..., 3)`` of ``x, y, heading`` (heading unwrapped).
    """
    x0, y0, th0, kappa, u = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (x0, y0, th0, kappa, u))
    )
    turning = kappa != 0.0
    k = np.where(turning, kappa, 1.0)  # safe divisor on straight pieces
    th1 = th0 + kappa * u
    x = np.where(turning, x0 + (np.sin(th1) - np.sin(th0)) / k, x0 + u * np.cos(th0))
    y = np.where(turning, y0 - (np.cos(th1) - np.cos(th0)) / k, y0 + u * np.sin(th0))
    return np.stack([x, y, th1], axis=-1)


@dataclass(frozen=True)
class DubinsPath:
    """A planar Dubins path (one word, three constant-curvature pieces).

    Parameters
    ----------
    start, end : tuple of float
        Poses ``(x_m, y_m, heading_rad)``.
    rho : float
        Turning radius of the arcs, metres.
    word : str
        One of :data:`WORDS`.
    segment_lengths : tuple of float
        Arc length of each piece, metres (>= 0).

    Notes
    -----
    Headings produced by :meth:`pose_at` / :meth:`sample` are continuous
    (unwrapped) and start at ``start[2]``; the final heading equals ``end[2]``
    modulo ``2 pi``.  Pass ``wrap_heading=True`` to :meth:`sample` to get
    them in ``[-pi, pi)`` instead.
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    rho: float
    word: str
    segment_lengths: tuple[float, float, float]
    # Poses at the start of each piece and at the end (propagated, unwrapped).
    _knots: tuple[tuple[float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.word not in _WORD_SIGNS:
            raise ValueError(f"word must be one of {WORDS}, got {self.word!r}")
        x0, y0, th0 = (float(v) for v in self.start)
        pose = (x0, y0, th0)
        knots = [pose]
        for sign, seg in zip(_WORD_SIGNS[self.word], self.segment_lengths):
            pose = _advance(*pose, sign / self.rho, seg)
            knots.append(pose)
        object.__setattr__(self, "_knots", tuple(knots))

    @property
    def length(self) -> float:
        """Total arc length, metres."""
        a, b, c = self.segment_lengths
        return a + b + c

    @property
    def segment_curvatures(self) -> tuple[float, float, float]:
        """Signed curvature of each piece, 1/m (+ left, - right, 0 straight)."""
        return tuple(s / self.rho for s in _WORD_SIGNS[self.word])  # type: ignore[return-value]

    @property
    def end_heading_unwrapped(self) -> float:
        """Heading at the end of the path without wrapping, radians."""
        return self._knots[-1][2]

    def _locate(self, s_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b, _ = self.segment_lengths
        s = np.clip(np.asarray(s_m, dtype=np.float64), 0.0, self.length)
        idx = np.searchsorted(np.array([a, a + b]), s, side="right")
        start = np.array([0.0, a, a + b])[idx]
        return idx, s - start

    def pose_at(self, s_m) -> np.ndarray:
        """Pose(s) at arc length(s) ``s_m`` from the start (clipped to [0, length]).

        Parameters
        ----------
        s_m : float or array_like
            Arc length along the path, metres.

        Returns
        -------
        ndarray, shape (..., 3)
            ``x_m, y_m, heading_rad`` (heading unwrapped).
        """
        idx, u = self._locate(s_m)
        knots = np.asarray(self._knots[:3])
        kap = np.asarray(self.segment_curvatures)
        k = knots[idx]
        return advance_array(k[..., 0], k[..., 1], k[..., 2], kap[idx], u)

    def curvature_at(self, s_m) -> np.ndarray:
        """Signed curvature (1/m) at arc length(s) ``s_m``; piece boundaries take the later piece."""
        idx, _ = self._locate(s_m)
        return np.asarray(self.segment_curvatures)[idx]

    def sample_s(self, step_m: float) -> np.ndarray:
        """Arc-length stations used by :meth:`sample`: uniform, spacing <= ``step_m``."""
        if not (step_m > 0.0):
            raise ValueError(f"step_m must be > 0 metres, got {step_m!r}")
        L = self.length
        if L <= 0.0:
            return np.zeros(1)
        n = max(1, math.ceil(L / step_m))
        return np.linspace(0.0, L, n + 1)

    def sample(self, step_m: float, *, wrap_heading: bool = False) -> np.ndarray:
        """Poses along the path every <= ``step_m`` metres of arc length.

        Parameters
        ----------
        step_m : float
            Maximum spacing between consecutive samples along the curve (so
            also between their positions), metres.
        wrap_heading : bool
            Wrap headings to ``[-pi, pi)`` instead of keeping them continuous.

        Returns
        -------
        ndarray, shape (N, 3)
            Columns ``x_m, y_m, heading_rad``.  Row 0 is ``start``; the last
            row is ``end`` (position exact, heading equal modulo 2 pi, exact
            unless the path turns by a net multiple of 2 pi).  A zero-length
            path gives one row.
        """
        s = self.sample_s(step_m)
        out = self.pose_at(s)
        out[0] = self.start
        if len(out) > 1:
            # Spread the propagation round-off linearly over the path so the
            # last row is the exact goal without a kink at the end (heading
            # kept on the propagated 2*pi branch).
            th_end = float(self.end[2])
            k = round((out[-1, 2] - th_end) / TWO_PI)
            err = np.array([self.end[0], self.end[1], th_end + k * TWO_PI]) - out[-1]
            out += (s / s[-1])[:, None] * err
            out[-1] = (self.end[0], self.end[1], th_end + k * TWO_PI)
        if wrap_heading:
            out[:, 2] = wrap_angle(out[:, 2])
        return out

    def curvature_profile(self, step_m: float) -> np.ndarray:
        """Signed curvature (1/m) at each row of :meth:`sample` ``(step_m)``."""
        return self.curvature_at(self.sample_s(step_m))


def _scaled(w: tuple[float, float, float], rho: float) -> tuple[float, float, float]:
    return (w[0] * rho, w[1] * rho, w[2] * rho)


def dubins_words(
    q0: Sequence[float], q1: Sequence[float], rho: float
) -> dict[str, tuple[float, float, float] | None]:
    """Segment lengths of all six Dubins words between two poses.

    Parameters
    ----------
    q0, q1 : sequence of float
        Start and goal poses ``(x_m, y_m, heading_rad)``.
    rho : float
        Minimum turning radius, metres (> 0).

    Returns
    -------
    dict
        ``word -> (l1_m, l2_m, l3_m)`` arc lengths in metres, or ``None`` when
        the word cannot join the poses (CSC inner tangents need separated
        circles, CCC words need end circles closer than ``4 rho``).
    """
    rho = check_rho(rho)
    q0, q1 = _as_pose(q0, "q0"), _as_pose(q1, "q1")
    raw = words_normalised(*normalised_frame(q0, q1, rho))
    return {w: (None if v is None else _scaled(v, rho)) for w, v in zip(WORDS, raw)}


def dubins_path(q0: Sequence[float], q1: Sequence[float], rho: float, word: str) -> DubinsPath | None:
    """The Dubins path of a given ``word`` between two poses, or ``None`` if infeasible."""
    rho = check_rho(rho)
    if word not in _WORD_SIGNS:
        raise ValueError(f"word must be one of {WORDS}, got {word!r}")
    q0, q1 = _as_pose(q0, "q0"), _as_pose(q1, "q1")
    w = words_normalised(*normalised_frame(q0, q1, rho))[WORDS.index(word)]
    if w is None:
        return None
    return DubinsPath(q0, q1, rho, word, _scaled(w, rho))


def shortest_normalised(q0, q1, rho) -> tuple[int, tuple[float, float, float]]:
    best_i, best, best_len = -1, (0.0, 0.0, 0.0), math.inf
    for i, w in enumerate(words_core(*normalised_frame(q0, q1, rho))):
        n = w[0] + w[1] + w[2]
        if n < best_len:  # False for NaN (infeasible)
            best_i, best, best_len = i, w, n
    return best_i, best


def dubins_shortest(q0: Sequence[float], q1: Sequence[float], rho: float) -> DubinsPath:
    """Shortest bounded-curvature path from ``q0`` to ``q1``.

    Parameters
    ----------
    q0, q1 : sequence of float
        Start and goal poses ``(x_m, y_m, heading_rad)``.
    rho : float
        Minimum turning radius, metres (> 0).

    Returns
    -------
    DubinsPath
        The shortest of the six words (``q0 == q1`` gives a zero-length
        ``LSL``).  LSL and RSR are feasible for every pose pair, so this never
        fails.

    Raises
    ------
    ValueError
        If ``rho`` is not a finite positive number or a pose is malformed.
    """
    rho = check_rho(rho)
    q0, q1 = _as_pose(q0, "q0"), _as_pose(q1, "q1")
    i, w = shortest_normalised(q0, q1, rho)
    return DubinsPath(q0, q1, rho, WORDS[i], _scaled(w, rho))


def dubins_length(q0: Sequence[float], q1: Sequence[float], rho: float) -> float:
    """Length (metres) of the shortest Dubins path, without building the path object."""
    rho = check_rho(rho)
    _, w = shortest_normalised(_as_pose(q0, "q0"), _as_pose(q1, "q1"), rho)
    return (w[0] + w[1] + w[2]) * rho
