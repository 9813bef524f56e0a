"""3D Dubins paths for a vehicle with a turning-radius and a pitch limit.

A pose is ``(x_m, y_m, z_m, heading_rad)``; the vehicle is level (pitch 0) at
both ends.  Two models are offered.

``model="vana_owen"`` (default; Vana, Alves Neto, Faigl & Macharet 2020 and
OMPL's ``VanaOwenStateSpace``, Moll 2024)
    The *3D* curvature is bounded by ``1 / rho`` and the pitch (flight-path
    angle) is continuous with ``|pitch| <= pitch_max``.  The path is
    decoupled: its horizontal projection has radius ``R >= rho`` (a prefix
    arc -- helix loops and/or a pre-turn -- then a planar Dubins word) and its
    height profile ``z(s)`` over horizontal arc length ``s`` is a planar
    Dubins path of radius ``Rv`` with ``1/R**2 + 1/Rv**2 = 1/rho**2``:
    pitch-up arc, straight climb, pitch-down arc.  That bounds the 3D
    curvature, ``kappa**2 = kappa_h**2 cos(gamma)**4 + kappa_v**2 <= 1/rho**2``.
    ``R`` is chosen by a global search (log grid over ``R``, every word, loop
    counts and pre-turns, then root finding / golden section), so the result
    is never longer than OMPL's local search on the same model and often
    much shorter.

``model="airplane"`` (Chitsaz & LaValle 2007; Owen, Beard & McLain 2014)
    Classical Dubins airplane: the *horizontal* turning radius is ``>= rho``
    and ``|pitch| <= pitch_max`` but pitch may jump.  The optimum flies a
    horizontal curve of length ``L`` at constant climb angle
    ``atan(|dz| / L)``: the 2D Dubins path when that is steep enough,
    otherwise a curve lengthened (intermediate turn, helix loops, larger
    radius) to exactly ``L = |dz| / tan(pitch_max)``, length
    ``|dz| / sin(pitch_max)``.  It relaxes ``vana_owen``, so its length is a
    lower bound for it.

The altitude *case* follows Owen et al.: with ``L_h`` the 2D Dubins length at
radius ``rho``, ``low`` when ``|dz| <= L_h tan(pitch_max)``, ``high`` when
``|dz| > (L_h + 2 pi rho) tan(pitch_max)``, else ``medium``.

The search is compiled with numba (``cache=True``); the first call in a fresh
environment pays a few seconds of compilation.  See ``docs/dubins.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from .dubins import (
    TWO_PI,
    WORDS,
    DubinsPath,
    _check_rho,
    _mod2pi,
    _normalised_frame,
    _shortest_normalised,
    _words_core,
    _words_normalised,
    advance_array,
    word_domain_boundaries,
    words_normalised_array,
    wrap_angle,
)

__all__ = [
    "MODELS",
    "Dubins3DPath",
    "altitude_case",
    "dubins3d_shortest",
    "max_curvature_3d",
    "max_curvature_and_pitch",
]

MODELS = ("vana_owen", "airplane")

# Horizontal radius is searched as R = rho * (1 + e) over log-spaced e.  Tiny e
# (R -> rho) gives a huge vertical radius, useful for very gentle climbs; the
# top end R = 1e4 rho makes Rv = rho to ~1e-8 relative.
_E_MIN_LOG10, _E_MAX_LOG10, _E_PER_DECADE = -13.0, 4.0, 24
# Pre-turn angles tried per radius and direction before root finding, and the
# stride (in radius grid points) of the pre-turn scan.
_PRE_TURN_SAMPLES = 48
_PRE_TURN_STRIDE = 3
# Height differences below this (metres) are treated as level flight.
_FLAT_DZ_M = 1e-12
# Relative slack when accepting a vertical climb angle at the pitch limit.
_PITCH_SLACK = 1e-12


# --------------------------------------------------------------------------
# vertical (s, z) profile: up-arc, straight climb, down-arc, level at both ends


def _vertical_profile(S: float, h: float, Rv: float, pm: float) -> tuple[float, float] | None:
    """Climb ``h >= 0`` over horizontal distance ``S`` with vertical radius ``Rv``.

    The only valid level-to-level profile is an up-arc of angle ``a``, a
    straight climb at pitch ``a`` and a down-arc of angle ``a`` (the (s, z)
    Dubins word LSR).  With ``l`` the straight length,
    ``l**2 = S**2 + h**2 - 4 h Rv`` and ``tan(a / 2) = h / (S + l)`` (a
    cancellation-free form of the tangent construction).

    Returns
    -------
    (a_rad, l_m) or None
        ``None`` when infeasible (circles overlap or ``a > pm``).
    """
    l2 = S * S + h * (h - 4.0 * Rv)
    if l2 < 0.0 or S <= 0.0:
        return None
    l = math.sqrt(l2)
    a = 2.0 * math.atan(h / (S + l))
    if a > pm * (1.0 + _PITCH_SLACK):
        return None
    return min(a, pm), l


# --------------------------------------------------------------------------
# path object


@dataclass(frozen=True)
class Dubins3DPath:
    """A 3D Dubins path.

    The horizontal projection is a *prefix arc* (pre-turn and/or full helix
    loops) of radius ``horizontal_radius`` followed by the planar Dubins path
    ``horizontal``; the height profile along it is described by
    ``vertical_radius``, ``climb_angle`` and ``vertical_segment_lengths``.

    Attributes
    ----------
    start, end : tuple of float
        Poses ``(x_m, y_m, z_m, heading_rad)``; the vehicle is level at both
        ends for ``vana_owen``.
    rho : float
        Minimum turning radius of the vehicle, metres (bound on the 3D
        curvature for ``vana_owen``, on the horizontal one for ``airplane``).
    pitch_max : float
        Pitch (flight-path angle) limit, radians.
    case : str
        ``"low"``, ``"medium"`` or ``"high"`` altitude (Owen et al. 2014), see
        :func:`altitude_case`.
    length : float
        3D arc length, metres.
    horizontal : DubinsPath
        Planar Dubins path flown after the prefix arc, radius
        ``horizontal_radius``; its start heading is unwrapped (start heading
        plus ``prefix_turn``).
    horizontal_radius : float
        ``R >= rho`` of every horizontal arc, metres.
    vertical_radius : float
        ``Rv`` of the two pitch-changing arcs of the height profile, metres
        (``inf`` for level paths and for ``airplane``).
    prefix_turn : float
        Signed heading change of the prefix arc flown first, radians (+ left);
        ``n_loops`` full turns plus an optional pre-turn.
    climb_angle : float
        Pitch of the straight climb, radians, signed (+ climbing).
    vertical_segment_lengths : tuple of float
        3D arc lengths of the pitch-up arc, the straight climb and the
        pitch-down arc, metres (``(0, length, 0)`` for ``airplane`` / level).
    model : str
        One of :data:`MODELS`.
    """

    start: tuple[float, float, float, float]
    end: tuple[float, float, float, float]
    rho: float
    pitch_max: float
    case: str
    length: float
    horizontal: DubinsPath
    horizontal_radius: float
    vertical_radius: float
    prefix_turn: float
    climb_angle: float
    vertical_segment_lengths: tuple[float, float, float]
    model: str

    @property
    def n_loops(self) -> int:
        """Number of full helix turns in the prefix arc."""
        return int(abs(self.prefix_turn) // TWO_PI)

    @property
    def prefix_length(self) -> float:
        """Horizontal length of the prefix arc, metres."""
        return abs(self.prefix_turn) * self.horizontal_radius

    @property
    def horizontal_length(self) -> float:
        """Length of the horizontal projection (prefix arc + Dubins), metres."""
        return self.prefix_length + self.horizontal.length

    def _vertical_at(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(horizontal arc length, height gain, pitch) at 3D arc length ``sigma``."""
        sign = 1.0 if self.end[2] >= self.start[2] else -1.0
        g = abs(self.climb_angle)
        a1, ls, a2 = self.vertical_segment_lengths
        if not math.isfinite(self.vertical_radius):
            return sigma * math.cos(g), sign * sigma * math.sin(g), np.full_like(sigma, sign * g)
        Rv, S, h = self.vertical_radius, self.horizontal_length, abs(self.end[2] - self.start[2])
        up = sigma <= a1
        down = sigma > a1 + ls
        u_up = np.minimum(sigma, a1) / Rv
        u_st = np.clip(sigma - a1, 0.0, ls)
        u_dn = np.clip(self.length - sigma, 0.0, a2) / Rv
        s = np.where(
            up,
            Rv * np.sin(u_up),
            np.where(down, S - Rv * np.sin(u_dn), Rv * math.sin(g) + u_st * math.cos(g)),
        )
        # 2 Rv sin^2(x/2) == Rv (1 - cos x), without cancellation for huge Rv
        z = np.where(
            up,
            2.0 * Rv * np.sin(0.5 * u_up) ** 2,
            np.where(
                down,
                h - 2.0 * Rv * np.sin(0.5 * u_dn) ** 2,
                2.0 * Rv * math.sin(0.5 * g) ** 2 + u_st * math.sin(g),
            ),
        )
        pitch = np.where(up, u_up, np.where(down, u_dn, g))
        return s, sign * z, sign * pitch

    def _horizontal_at(self, s: np.ndarray) -> np.ndarray:
        out = self.horizontal.pose_at(s - self.prefix_length)
        if self.prefix_turn != 0.0:
            x0, y0, _, th0 = self.start
            kappa = math.copysign(1.0 / self.horizontal_radius, self.prefix_turn)
            pre = advance_array(x0, y0, th0, kappa, np.minimum(s, self.prefix_length))
            out = np.where((s < self.prefix_length)[:, None], pre, out)
        return out

    def pose_at(self, sigma_m) -> np.ndarray:
        """States at 3D arc length(s) ``sigma_m`` (clipped to [0, length]).

        Returns
        -------
        ndarray, shape (N, 5)
            ``x_m, y_m, z_m, heading_rad, pitch_rad`` (heading unwrapped,
            pitch positive when climbing).
        """
        sigma = np.clip(np.atleast_1d(np.asarray(sigma_m, dtype=np.float64)), 0.0, self.length)
        s, dz, pitch = self._vertical_at(sigma)
        hor = self._horizontal_at(np.clip(s, 0.0, self.horizontal_length))
        return np.column_stack([hor[:, 0], hor[:, 1], self.start[2] + dz, hor[:, 2], pitch])

    def sample(self, step_m: float, *, wrap_heading: bool = False) -> np.ndarray:
        """States every <= ``step_m`` metres of 3D arc length.

        Parameters
        ----------
        step_m : float
            Maximum spacing along the curve (hence also between positions), m.
        wrap_heading : bool
            Wrap headings to ``[-pi, pi)`` instead of keeping them continuous.

        Returns
        -------
        ndarray, shape (N, 5)
            Columns ``x_m, y_m, z_m, heading_rad, pitch_rad``.  Row 0 is the
            start, the last row the end (position exact, heading equal modulo
            2 pi).  Pitch is 0 at both ends for ``vana_owen`` and the constant
            climb angle for ``airplane``.  A zero-length path gives one row.
        """
        if not (step_m > 0.0):
            raise ValueError(f"step_m must be > 0 metres, got {step_m!r}")
        n = max(1, math.ceil(self.length / step_m)) if self.length > 0.0 else 0
        sigma = np.linspace(0.0, self.length, n + 1)
        out = self.pose_at(sigma)
        out[0, :4] = self.start
        if n:
            # spread propagation round-off linearly so the end is exact without a kink
            th_end = float(self.end[3])
            k = round((out[-1, 3] - th_end) / TWO_PI)
            target = np.array([*self.end[:3], th_end + k * TWO_PI])
            out[:, :4] += (sigma / sigma[-1])[:, None] * (target - out[-1, :4])
            out[-1, :4] = target
        if wrap_heading:
            out[:, 3] = wrap_angle(out[:, 3])
        return out


# --------------------------------------------------------------------------
# solvers


def _as_pose4(q: Sequence[float], name: str) -> tuple[float, float, float, float]:
    try:
        x, y, z, th = (float(v) for v in q)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pose (x_m, y_m, z_m, heading_rad), got {q!r}") from None
    if not all(math.isfinite(v) for v in (x, y, z, th)):
        raise ValueError(f"{name} must be finite, got {q!r}")
    return (x, y, z, th)


def _check_pitch(pitch_max: float) -> float:
    pm = float(pitch_max)
    if not (0.0 < pm < 0.5 * math.pi):
        raise ValueError(f"pitch_max must be in (0, pi/2) radians, got {pitch_max!r}")
    return pm


def altitude_case(q0: Sequence[float], q1: Sequence[float], rho: float, pitch_max: float) -> str:
    """Owen et al. (2014) altitude case of a pose pair: ``"low"``, ``"medium"`` or ``"high"``.

    With ``L_h`` the 2D Dubins length at radius ``rho``: low when
    ``|dz| <= L_h tan(pitch_max)``, high when
    ``|dz| > (L_h + 2 pi rho) tan(pitch_max)``, medium otherwise.
    """
    rho, pm = _check_rho(rho), _check_pitch(pitch_max)
    q0, q1 = _as_pose4(q0, "q0"), _as_pose4(q1, "q1")
    _, w = _shortest_normalised((q0[0], q0[1], q0[3]), (q1[0], q1[1], q1[3]), rho)
    return _case(abs(q1[2] - q0[2]), rho * sum(w), rho, pm)


def _case(h: float, L_h: float, rho: float, pm: float) -> str:
    t = math.tan(pm)
    if h <= L_h * t:
        return "low"
    if h > (L_h + TWO_PI * rho) * t:
        return "high"
    return "medium"


class _Problem:
    """One 3D query in a frame with the start at the horizontal origin."""

    def __init__(self, q0, q1, rho, pm):
        self.q0, self.q1, self.rho, self.pm = q0, q1, rho, pm
        self.th0 = q0[3]
        self.p1 = (q1[0] - q0[0], q1[1] - q0[1], q1[3])
        self.alpha, self.beta, self.D = _normalised_frame((0.0, 0.0, q0[3]), self.p1, 1.0)
        self.h = abs(q1[2] - q0[2])

    def word_len(self, i: int, R: float) -> float:
        """Length (m) of word ``i`` at radius ``R``, nan if infeasible."""
        w = _words_core(self.alpha, self.beta, self.D / R)[i]
        return R * (w[0] + w[1] + w[2])


def _root_feasible(g, a: float, b: float, iters: int = 100) -> float:
    """Point within round-off of a sign change of ``g`` in (a, b), on the side where ``g >= 0``.

    ``g(b) >= 0``; ``g(a) < 0`` or nan.  Regula falsi (Illinois) while both
    ends are finite, bisection otherwise (jumps, nan).
    """
    ga, gb = g(a), g(b)
    side = 0
    for _ in range(iters):
        if abs(b - a) <= 1e-14 * max(1.0, abs(a), abs(b)):
            break
        m = 0.5 * (a + b)
        if math.isfinite(ga) and math.isfinite(gb) and ga < 0.0 <= gb:
            mf = b - gb * (b - a) / (gb - ga)
            if min(a, b) < mf < max(a, b):
                m = mf
        gm = g(m)
        if gm >= 0.0:  # False for nan
            b, gb = m, gm
            if side == 1:
                ga *= 0.5
            side = 1
            if gm <= 1e-14 * (1.0 + abs(gm)):
                break
        else:
            a, ga = m, gm
            if side == -1:
                gb *= 0.5
            side = -1
    return b


def _e_grid(e_max: float, extra: Sequence[float] = (), per_decade: int = _E_PER_DECADE) -> np.ndarray:
    hi = min(_E_MAX_LOG10, math.log10(e_max))
    n = max(8, int(math.ceil((hi - _E_MIN_LOG10) * per_decade)) + 1)
    e = np.logspace(_E_MIN_LOG10, hi, n)
    lo_e, hi_e = e[0], e[-1]
    extra = [x for x in extra if lo_e < x < hi_e]
    return np.unique(np.concatenate([e, extra])) if extra else e


# --------------------------------------------------------------------------
# compiled search for the vana_owen model
#
# Structure used (see docs/dubins.md): for a horizontal radius R the climb is
# feasible iff the horizontal run S >= s_min(R), the 3D length grows with S,
# and the "exact" length V(s_min(R)) falls as R grows (tighter vertical arcs).
# So candidates are (a) interior minima along a (word, loops) branch, (b) the
# ends of a branch's feasible stretch (a root S(R) = s_min(R) or a radius
# where the word stops existing), (c) pre-turned paths whose run equals
# s_min(R) exactly, best at the largest such R.  V(s_min(R)) is a rigorous
# lower bound on everything at radii <= R, which prunes the search.


@njit(cache=True)
def _nb_rv(rho, e):
    return rho * (1.0 + e) / math.sqrt(e * (2.0 + e))


@njit(cache=True)
def _nb_smin(h, Rv, pm):
    knee = 2.0 * Rv * (1.0 - math.cos(pm))
    if h >= knee:
        return 2.0 * Rv * math.sin(pm) + (h - knee) / math.tan(pm)
    return math.sqrt(max(h * (4.0 * Rv - h), 0.0))


@njit(cache=True)
def _nb_vexact(h, Rv, pm):
    """3D length when the run is exactly s_min (climb at the limit / two arcs)."""
    knee = 2.0 * Rv * (1.0 - math.cos(pm))
    if h >= knee:
        return 2.0 * Rv * pm + (h - knee) / math.sin(pm)
    return 4.0 * Rv * math.asin(min(1.0, math.sqrt(h / (4.0 * Rv))))


@njit(cache=True)
def _nb_vlen(S, h, Rv, pm):
    if not (S > 0.0):
        return math.inf
    l2 = S * S + h * (h - 4.0 * Rv)
    if l2 < 0.0:
        return math.inf
    l = math.sqrt(l2)
    a = 2.0 * math.atan(h / (S + l))
    if a > pm * (1.0 + _PITCH_SLACK):
        return math.inf
    return 2.0 * Rv * min(a, pm) + l


@njit(cache=True)
def _nb_shortest(alpha, beta, d):
    ws = _words_core(alpha, beta, d)
    best = math.inf
    for i in range(6):
        n = ws[i][0] + ws[i][1] + ws[i][2]
        if n < best:
            best = n
    return best


@njit(cache=True)
def _nb_branch_S(u, i, k, alpha, beta, D, rho):
    e = math.exp(u)
    R = rho * (1.0 + e)
    w = _words_core(alpha, beta, D / R)[i]
    return R * (w[0] + w[1] + w[2]) + (TWO_PI * k) * R


@njit(cache=True)
def _nb_branch_f(u, i, k, alpha, beta, D, rho, h, pm):
    e = math.exp(u)
    return _nb_vlen(_nb_branch_S(u, i, k, alpha, beta, D, rho), h, _nb_rv(rho, e), pm)


@njit(cache=True)
def _nb_branch_g(u, i, k, alpha, beta, D, rho, h, pm):
    e = math.exp(u)
    return _nb_branch_S(u, i, k, alpha, beta, D, rho) - _nb_smin(h, _nb_rv(rho, e), pm)


@njit(cache=True)
def _nb_branch_edge(u_bad, u_good, i, k, alpha, beta, D, rho, h, pm):
    """Feasibility boundary of a branch between an infeasible and a feasible radius."""
    gb = _nb_branch_g(u_bad, i, k, alpha, beta, D, rho, h, pm)
    gg = _nb_branch_g(u_good, i, k, alpha, beta, D, rho, h, pm)
    side = 0
    for _ in range(100):
        if abs(u_good - u_bad) <= 1e-14 * max(1.0, abs(u_good)):
            break
        m = 0.5 * (u_bad + u_good)
        if gb < 0.0 <= gg:  # regula falsi on the run deficit while it is continuous
            mf = u_good - gg * (u_good - u_bad) / (gg - gb)
            if min(u_bad, u_good) < mf < max(u_bad, u_good):
                m = mf
        gm = _nb_branch_g(m, i, k, alpha, beta, D, rho, h, pm)
        if math.isfinite(_nb_branch_f(m, i, k, alpha, beta, D, rho, h, pm)):
            u_good, gg = m, gm
            if side == 1:
                gb *= 0.5
            side = 1
        else:
            u_bad, gb = m, gm
            if side == -1:
                gg *= 0.5
            side = -1
    return u_good


@njit(cache=True)
def _nb_branch_golden(a, b, i, k, alpha, beta, D, rho, h, pm):
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c = b - g * (b - a)
    d = a + g * (b - a)
    fc = _nb_branch_f(c, i, k, alpha, beta, D, rho, h, pm)
    fd = _nb_branch_f(d, i, k, alpha, beta, D, rho, h, pm)
    for _ in range(80):
        if b - a <= 1e-13 * max(1.0, abs(a)):
            break
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = _nb_branch_f(c, i, k, alpha, beta, D, rho, h, pm)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = _nb_branch_f(d, i, k, alpha, beta, D, rho, h, pm)
    if fc < fd:
        return fc, c
    return fd, d


@njit(cache=True)
def _nb_pre_S(R, phi, sgn, th0, x1, y1, th1):
    """Horizontal run of a pre-turn ``sgn * phi`` at radius R, then the shortest Dubins path."""
    th = th0 + sgn * phi
    x = sgn * R * (math.sin(th) - math.sin(th0))
    y = -sgn * R * (math.cos(th) - math.cos(th0))
    dx = x1 - x
    dy = y1 - y
    dist = math.hypot(dx, dy)
    chord = math.atan2(dy, dx) if dist > 0.0 else 0.0
    return R * (phi + _nb_shortest(_mod2pi(th - chord), _mod2pi(th1 - chord), dist / R))


@njit(cache=True)
def _nb_pre_hit(R, sgn, base, smin, M, th0, x1, y1, th1):
    """Smallest pre-turn whose run (+ ``base`` of loops) reaches ``smin``: (phi, run) or (-1, nan)."""
    a = 0.0
    ga = _nb_pre_S(R, 0.0, sgn, th0, x1, y1, th1) + base - smin
    for m in range(1, M + 1):
        b = TWO_PI * m / M
        gb = _nb_pre_S(R, b, sgn, th0, x1, y1, th1) + base - smin
        if gb >= 0.0:
            run = gb + smin  # true run at b (gb itself gets Illinois-scaled below)
            side = 0
            for it in range(100):
                if b - a <= 1e-14 * max(1.0, b):
                    break
                if it >= 30 and run - smin > 1e-6 * smin:
                    break  # a jump of the run, not a crossing: b is good enough
                mid = 0.5 * (a + b)
                if ga < 0.0 <= gb:
                    mf = b - gb * (b - a) / (gb - ga)
                    if a < mf < b:
                        mid = mf
                gm = _nb_pre_S(R, mid, sgn, th0, x1, y1, th1) + base - smin
                if gm >= 0.0:
                    b, gb, run = mid, gm, gm + smin
                    if side == 1:
                        ga *= 0.5
                    side = 1
                    if gm <= 1e-15 * smin:
                        break
                else:
                    a, ga = mid, gm
                    if side == -1:
                        gb *= 0.5
                    side = -1
            return b, run
        a, ga = b, gb
    return -1.0, math.nan


@njit(cache=True)
def _nb_search(u, alpha, beta, D, th0, x1, y1, th1, h, rho, pm, M):
    """Global search over R = rho (1 + exp(u)); returns the best candidate.

    Returns ``(length, kind, u, word, loops, sgn, phi, run)`` with kind 0 for
    a (word, loops) branch and 1 for a pre-turned path.
    """
    N = u.shape[0]
    e = np.exp(u)
    R = rho * (1.0 + e)
    Rv = np.empty(N)
    smin = np.empty(N)
    vex = np.empty(N)
    for j in range(N):
        Rv[j] = _nb_rv(rho, e[j])
        smin[j] = _nb_smin(h, Rv[j], pm)
        vex[j] = _nb_vexact(h, Rv[j], pm)
    s = np.empty((6, N))
    k = np.zeros((6, N))
    V = np.empty((6, N))
    LR = np.full(N, math.inf)
    best = (math.inf, 0, 0.0, 0, 0.0, 1.0, 0.0, 0.0)
    for j in range(N):
        ws = _words_core(alpha, beta, D / R[j])
        for i in range(6):
            sw = R[j] * (ws[i][0] + ws[i][1] + ws[i][2])
            s[i, j] = sw
            if sw < LR[j]:
                LR[j] = sw
            if not (sw >= 0.0):
                V[i, j] = math.inf
                continue
            kk = 0.0
            if sw < smin[j]:
                # fewest helix loops that make the climb feasible
                kk = math.ceil((smin[j] - sw) / (TWO_PI * R[j]))
                if sw + (TWO_PI * kk) * R[j] < smin[j]:
                    kk += 1.0
            k[i, j] = kk
            V[i, j] = _nb_branch_f(u[j], i, kk, alpha, beta, D, rho, h, pm)
            if V[i, j] < best[0]:
                best = (V[i, j], 0, u[j], i, kk, 1.0, 0.0,
                        _nb_branch_S(u[j], i, kk, alpha, beta, D, rho))

    # (a), (b): refine the (word, loops) branches around each grid point, from
    # the largest radius down: the bound vex falls with R, so the most
    # promising exact hits come first and prune the rest
    for j in range(N - 1, -1, -1):
        if vex[min(j + 1, N - 1)] >= best[0]:
            break  # nothing at this or any smaller radius can beat the incumbent
        for i in range(6):
            if not math.isfinite(V[i, j]):
                continue
            kk = k[i, j]
            # the 3D length is at least the horizontal run, which varies smoothly
            # along the branch: skip branches whose nearby runs are already too long
            run_lb = s[i, j] + (TWO_PI * kk) * R[j]
            for jn in (max(j - 1, 0), min(j + 1, N - 1)):
                rn = s[i, jn] + (TWO_PI * kk) * R[jn]
                if rn < run_lb:
                    run_lb = rn
            if 0.99 * run_lb >= best[0]:
                continue
            lo, hi = u[max(j - 1, 0)], u[min(j + 1, N - 1)]
            f_lo = _nb_vlen(s[i, max(j - 1, 0)] + (TWO_PI * kk) * R[max(j - 1, 0)], h, Rv[max(j - 1, 0)], pm)
            f_hi = _nb_vlen(s[i, min(j + 1, N - 1)] + (TWO_PI * kk) * R[min(j + 1, N - 1)], h,
                            Rv[min(j + 1, N - 1)], pm)
            lo_edge = j > 0 and not math.isfinite(f_lo)
            hi_edge = j < N - 1 and not math.isfinite(f_hi)
            if lo_edge:
                lo = _nb_branch_edge(u[j - 1], u[j], i, kk, alpha, beta, D, rho, h, pm)
                f_lo = _nb_branch_f(lo, i, kk, alpha, beta, D, rho, h, pm)
            if hi_edge:
                hi = _nb_branch_edge(u[j + 1], u[j], i, kk, alpha, beta, D, rho, h, pm)
                f_hi = _nb_branch_f(hi, i, kk, alpha, beta, D, rho, h, pm)
            cands = ((lo_edge, lo, u[j]), (hi_edge, u[j], hi), (V[i, j] <= f_lo and V[i, j] <= f_hi, lo, hi))
            for c in range(3):
                use, a, b = cands[c]
                if not use or not (b > a):
                    continue
                fg, ug = _nb_branch_golden(a, b, i, kk, alpha, beta, D, rho, h, pm)
                for fv, uv in ((fg, ug), (f_lo, lo), (f_hi, hi)):
                    if fv < best[0]:
                        best = (fv, 0, uv, i, kk, 1.0, 0.0, _nb_branch_S(uv, i, kk, alpha, beta, D, rho))

    # (c) pre-turned paths, from the largest radius down while the bound allows;
    # a coarser radius step here, exact hits are refined below
    for j in range(N - 1, -1, -_PRE_TURN_STRIDE):
        if vex[j] >= best[0]:
            break
        if not (LR[j] < smin[j]):
            continue
        kk = math.floor((smin[j] - LR[j]) / (TWO_PI * R[j]))
        exact = False
        for sgn in (1.0, -1.0):
            ph, run = _nb_pre_hit(R[j], sgn, (TWO_PI * kk) * R[j], smin[j], M, th0, x1, y1, th1)
            if ph >= 0.0:
                val = _nb_vlen(run, h, Rv[j], pm)
                if val < best[0]:
                    best = (val, 1, u[j], 0, kk, sgn, ph, run)
                if run - smin[j] <= 1e-9 * smin[j]:
                    exact = True
        if exact:
            # push R up to the largest radius that still allows an exact hit
            lo = u[j]
            hi = u[min(j + _PRE_TURN_STRIDE, N - 1)]
            for _ in range(40):
                if hi - lo <= 1e-10 * max(1.0, abs(lo)):
                    break
                mid = 0.5 * (lo + hi)
                em = math.exp(mid)
                Rm = rho * (1.0 + em)
                rvm = _nb_rv(rho, em)
                sm = _nb_smin(h, rvm, pm)
                Lm = Rm * _nb_shortest(alpha, beta, D / Rm)
                ok = False
                if Lm < sm:
                    km = math.floor((sm - Lm) / (TWO_PI * Rm))
                    for sgn in (1.0, -1.0):
                        ph, run = _nb_pre_hit(Rm, sgn, (TWO_PI * km) * Rm, sm, M, th0, x1, y1, th1)
                        if ph >= 0.0 and run - sm <= 1e-9 * sm:
                            ok = True
                            val = _nb_vlen(run, h, rvm, pm)
                            if val < best[0]:
                                best = (val, 1, mid, 0, km, sgn, ph, run)
                if ok:
                    lo = mid
                else:
                    hi = mid
            break
    return best


def _solve_vana_owen(q0, q1, rho, pm, case, e_max) -> Dubins3DPath:
    P = _Problem(q0, q1, rho, pm)
    # grid over R = rho (1 + e), plus the radii where words appear / vanish
    extra = []
    for dstar in word_domain_boundaries(P.alpha, P.beta):
        eb = P.D / (rho * dstar) - 1.0
        if eb > 0.0:
            extra += [eb * (1.0 - 1e-9), eb * (1.0 + 1e-9)]
    u = np.log(_e_grid(e_max, extra))
    fv, kind, uu, i, kk, sgn, ph, S = _nb_search(
        u, P.alpha, P.beta, P.D, P.th0, P.p1[0], P.p1[1], P.p1[2], P.h, rho, pm, _PRE_TURN_SAMPLES
    )
    if not math.isfinite(fv):  # pragma: no cover - LSL plus loops is always feasible
        raise RuntimeError(f"no feasible 3D Dubins path found between {q0} and {q1}")
    ee = math.exp(uu)
    RR = rho * (1.0 + ee)
    rv = _nb_rv(rho, ee)
    if kind == 0:
        # loops turn the way the word starts (a straight start loops left)
        sg = -1.0 if WORDS[i][0] == "R" else 1.0
        return _build_vana(P, case, RR, rv, sg, 0.0, kk, S, word=int(i))
    return _build_vana(P, case, RR, rv, sgn, ph, kk, S)


def _build_vana(P: _Problem, case: str, R: float, rv: float, sgn: float, phi: float, kk: float,
                S: float, word: int | None = None) -> Dubins3DPath:
    """Assemble the path found by the search.

    ``kk`` loops and a pre-turn ``phi`` (direction ``sgn``), then word
    ``word`` (the shortest Dubins path when None), climbing over the
    horizontal run ``S`` as evaluated by the search.
    """
    q0, q1 = P.q0, P.q1
    # same arithmetic as the search (_nb_pre_S / word_len, frame at the start position)
    th = P.th0 + sgn * phi
    if word is None:
        x = sgn * R * (math.sin(th) - math.sin(P.th0))
        y = -sgn * R * (math.cos(th) - math.cos(P.th0))
        i, w = _shortest_normalised((x, y, th), P.p1, R)
    else:
        x = y = 0.0
        i = word
        w = _words_normalised(P.alpha, P.beta, P.D / R)[i]
    assert w is not None
    prefix = sgn * (phi + TWO_PI * kk)
    hor = DubinsPath(
        (q0[0] + x, q0[1] + y, P.th0 + prefix), (q1[0], q1[1], q1[3]), R, WORDS[i],
        (w[0] * R, w[1] * R, w[2] * R),
    )
    prof = _vertical_profile(S, P.h, rv, P.pm)
    assert prof is not None
    a, l = prof
    sign = 1.0 if q1[2] >= q0[2] else -1.0
    return Dubins3DPath(
        start=q0, end=q1, rho=P.rho, pitch_max=P.pm, case=case, length=2.0 * rv * a + l,
        horizontal=hor, horizontal_radius=R, vertical_radius=rv, prefix_turn=prefix,
        climb_angle=sign * a, vertical_segment_lengths=(rv * a, l, rv * a), model="vana_owen",
    )


def _build_flat_or_airplane(q0, q1, rho, pm, case, model, R, i, prefix) -> Dubins3DPath:
    """Constant-pitch path (level when dz = 0) over a prefix arc + word ``i`` at radius ``R``."""
    th = q0[3] + prefix
    if prefix != 0.0:
        kappa = math.copysign(1.0 / R, prefix)
        xs = q0[0] + (math.sin(th) - math.sin(q0[3])) / kappa
        ys = q0[1] - (math.cos(th) - math.cos(q0[3])) / kappa
    else:
        xs, ys = q0[0], q0[1]
    p_start, p_end = (xs, ys, th), (q1[0], q1[1], q1[3])
    w = _words_normalised(*_normalised_frame(p_start, p_end, R))[i]
    assert w is not None
    hor = DubinsPath(p_start, p_end, R, WORDS[i], (w[0] * R, w[1] * R, w[2] * R))
    S = abs(prefix) * R + hor.length
    h = abs(q1[2] - q0[2])
    length = math.hypot(S, h)
    # min(): round-off at the limit.  A level vana_owen path keeps pitch 0 (the
    # sub-picometre dz is absorbed by the end-point correction of sample()).
    gamma = min(math.atan2(h, S), pm) if (h > 0.0 and model == "airplane") else 0.0
    sign = 1.0 if q1[2] >= q0[2] else -1.0
    return Dubins3DPath(
        start=q0, end=q1, rho=rho, pitch_max=pm, case=case, length=length, horizontal=hor,
        horizontal_radius=R, vertical_radius=math.inf, prefix_turn=prefix, climb_angle=sign * gamma,
        vertical_segment_lengths=(0.0, length, 0.0), model=model,
    )


def _build_airplane_pre(P: _Problem, case: str, R: float, sgn: float, phi: float, kk: float,
                        S: float) -> Dubins3DPath:
    """Constant-pitch path over ``kk`` loops, a pre-turn and the shortest Dubins path."""
    q0, q1 = P.q0, P.q1
    th = P.th0 + sgn * phi
    x = sgn * R * (math.sin(th) - math.sin(P.th0))
    y = -sgn * R * (math.cos(th) - math.cos(P.th0))
    i, w = _shortest_normalised((x, y, th), P.p1, R)
    prefix = sgn * (phi + TWO_PI * kk)
    hor = DubinsPath(
        (q0[0] + x, q0[1] + y, P.th0 + prefix), (q1[0], q1[1], q1[3]), R, WORDS[i],
        (w[0] * R, w[1] * R, w[2] * R),
    )
    length = math.hypot(S, P.h)
    sign = 1.0 if q1[2] >= q0[2] else -1.0
    return Dubins3DPath(
        start=q0, end=q1, rho=P.rho, pitch_max=P.pm, case=case, length=length, horizontal=hor,
        horizontal_radius=R, vertical_radius=math.inf, prefix_turn=prefix,
        climb_angle=sign * math.atan2(P.h, S), vertical_segment_lengths=(0.0, length, 0.0),
        model="airplane",
    )


def _solve_airplane(q0, q1, rho, pm, case, e_max, L_h, i_h) -> Dubins3DPath:
    h = abs(q1[2] - q0[2])
    if case == "low":
        return _build_flat_or_airplane(q0, q1, rho, pm, case, "airplane", rho, i_h, 0.0)

    # Need a horizontal curve of length exactly L* = h / tan(pm); any exact hit
    # gives the optimum h / sin(pm).  First try the most compact way (Owen et
    # al.'s intermediate turn): at the smallest radius, the most loops that do
    # not overshoot, then a pre-turn phi before the shortest Dubins path.
    P = _Problem(q0, q1, rho, pm)
    target = h / math.tan(pm)
    for RR in rho * (1.0 + np.concatenate([[0.0], _e_grid(e_max, per_decade=4)])):
        L_R = RR * _nb_shortest(P.alpha, P.beta, P.D / RR)
        if target <= L_R:
            break  # from here on plain words overshoot: use the radius search below
        kk = math.floor((target - L_R) / (TWO_PI * RR))
        for sgn in (1.0, -1.0):
            ph, run = _nb_pre_hit(RR, sgn, (TWO_PI * kk) * RR, target, _PRE_TURN_SAMPLES, P.th0, *P.p1)
            if ph >= 0.0 and run - target <= 1e-9 * target:
                return _build_airplane_pre(P, case, RR, sgn, ph, kk, run)

    # Otherwise enlarge the radius of some word until its length (plus loops)
    # hits L*; the first crossing (smallest radius) keeps the helix compact.
    e = np.concatenate([[0.0], _e_grid(e_max)])
    R = rho * (1.0 + e)
    s = R * words_normalised_array(P.alpha, P.beta, P.D / R).sum(axis=-1)  # (6, N)
    k_max = int(math.floor((target - L_h) / (TWO_PI * rho)))
    fallback = None  # (horizontal length, R, word, loops): least overshoot
    for kk in range(max(k_max, 0), -1, -1):
        gk = s + kk * TWO_PI * R - target
        for i in range(6):
            gi = gk[i]
            ok = np.isfinite(gi[:-1]) & np.isfinite(gi[1:])
            for j in np.flatnonzero(ok & (gi[:-1] <= 0.0) & (gi[1:] > 0.0)):

                def g(RR: float, i=i, kk=kk) -> float:
                    return P.word_len(i, RR) + kk * TWO_PI * RR - target

                # first point at/after the crossing with g >= 0; exact hit if g ~ 0 there
                RR = _root_feasible(g, float(R[j]), float(R[j + 1]))
                gv = g(RR)
                sgn = -1.0 if WORDS[i][0] == "R" else 1.0
                if abs(gv) <= 1e-9 * max(1.0, target):
                    return _build_flat_or_airplane(q0, q1, rho, pm, case, "airplane", RR, i,
                                                   sgn * TWO_PI * kk)
                if fallback is None or gv + target < fallback[0]:
                    fallback = (gv + target, RR, i, sgn * TWO_PI * kk)
        over = s + kk * TWO_PI * R
        over = np.where(np.isfinite(over) & (over >= target), over, np.inf)
        ii, jj = np.unravel_index(int(np.argmin(over)), over.shape)
        if np.isfinite(over[ii, jj]) and (fallback is None or over[ii, jj] < fallback[0]):
            sgn = -1.0 if WORDS[int(ii)][0] == "R" else 1.0
            fallback = (float(over[ii, jj]), float(R[jj]), int(ii), sgn * TWO_PI * kk)
    # No exact hit (length gaps of bounded-curvature paths): least overshoot.
    assert fallback is not None
    _S, RR, i, prefix = fallback
    return _build_flat_or_airplane(q0, q1, rho, pm, case, "airplane", RR, i, prefix)


def dubins3d_shortest(
    q0: Sequence[float],
    q1: Sequence[float],
    rho: float,
    pitch_max: float,
    *,
    model: str = "vana_owen",
    max_horizontal_radius: float | None = None,
) -> Dubins3DPath:
    """Shortest (to numerical tolerance) 3D Dubins path between level poses.

    Parameters
    ----------
    q0, q1 : sequence of float
        Start and goal poses ``(x_m, y_m, z_m, heading_rad)``, both level.
    rho : float
        Minimum turning radius, metres (> 0).
    pitch_max : float
        Maximum ``|pitch|`` (flight-path angle), radians, in (0, pi/2).
    model : {"vana_owen", "airplane"}
        Vehicle model, see the module docstring.
    max_horizontal_radius : float, optional
        Upper bound on the horizontal radius ``R`` of the climbing path,
        metres.  The unconstrained optimum sometimes trades a compact helix
        for a huge circle of nearly the same length; bound ``R`` to keep the
        footprint small (extra loops are added instead).  Default: ``1e4 rho``.

    Returns
    -------
    Dubins3DPath

    Raises
    ------
    ValueError
        On a non-positive ``rho``, ``pitch_max`` outside (0, pi/2), a bad
        pose, an unknown model or ``max_horizontal_radius <= rho`` with a
        height change to make.
    """
    rho, pm = _check_rho(rho), _check_pitch(pitch_max)
    q0, q1 = _as_pose4(q0, "q0"), _as_pose4(q1, "q1")
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    h = abs(q1[2] - q0[2])
    i_h, w = _shortest_normalised((q0[0], q0[1], q0[3]), (q1[0], q1[1], q1[3]), rho)
    L_h = rho * sum(w)
    case = _case(h, L_h, rho, pm)

    if h <= _FLAT_DZ_M:
        # level flight: the 2D Dubins path at the full turning rate
        return _build_flat_or_airplane(q0, q1, rho, pm, case, model, rho, i_h, 0.0)

    e_max = 10.0**_E_MAX_LOG10
    if max_horizontal_radius is not None:
        if not (max_horizontal_radius > rho):
            raise ValueError(
                "max_horizontal_radius must exceed rho to change altitude, got "
                f"{max_horizontal_radius!r} <= {rho!r} m"
            )
        e_max = min(e_max, max_horizontal_radius / rho - 1.0)
    if model == "airplane":
        return _solve_airplane(q0, q1, rho, pm, case, e_max, L_h, i_h)
    return _solve_vana_owen(q0, q1, rho, pm, case, e_max)


# --------------------------------------------------------------------------
# numerical checks


def _menger(P: np.ndarray) -> np.ndarray:
    """Curvature of the circle through each three consecutive points, 1/m."""
    a = P[1:-1] - P[:-2]
    b = P[2:] - P[1:-1]
    c = P[2:] - P[:-2]
    if P.shape[1] == 2:
        cross = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    else:
        cross = np.linalg.norm(np.cross(a, b), axis=1)
    den = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    tiny = den <= 1e-300
    return np.where(tiny, 0.0, 2.0 * cross / np.where(tiny, 1.0, den))


def max_curvature_and_pitch(samples) -> tuple[float, float]:
    """Maximum horizontal curvature and pitch, measured from sampled positions.

    Parameters
    ----------
    samples : array_like, shape (N, >=3)
        Positions ``x_m, y_m, z_m`` in the first three columns (extra columns
        are ignored), e.g. :meth:`Dubins3DPath.sample` output.

    Returns
    -------
    (kappa_h_max, pitch_max) : tuple of float
        Largest curvature (1/m) of the horizontal projection, from the circle
        through each three consecutive projected points (exact on circles),
        and the largest ``|atan2(dz, dxy)|`` (radians) over consecutive
        chords.  The chord pitch overestimates on horizontal arcs by a
        relative ``~(step * kappa)**2 / 24``; sample densely when comparing
        against a limit.
    """
    P = np.asarray(samples, dtype=np.float64)[:, :3]
    if len(P) < 2:
        return 0.0, 0.0
    d = np.diff(P, axis=0)
    pitch = np.arctan2(np.abs(d[:, 2]), np.hypot(d[:, 0], d[:, 1]))
    moving = np.linalg.norm(d, axis=1) > 0.0
    pmax = float(pitch[moving].max()) if moving.any() else 0.0
    xy = P[:, :2][np.r_[True, np.hypot(d[:, 0], d[:, 1]) > 0.0]]
    kmax = float(_menger(xy).max()) if len(xy) >= 3 else 0.0
    return kmax, pmax


def max_curvature_3d(samples) -> float:
    """Maximum 3D curvature (1/m) from consecutive sampled positions (see :func:`max_curvature_and_pitch`)."""
    P = np.asarray(samples, dtype=np.float64)[:, :3]
    if len(P) < 3:
        return 0.0
    keep = np.r_[True, np.linalg.norm(np.diff(P, axis=0), axis=1) > 0.0]
    P = P[keep]
    return float(_menger(P).max()) if len(P) >= 3 else 0.0
