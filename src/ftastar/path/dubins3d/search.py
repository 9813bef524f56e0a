"""Shortest 3D Dubins path between two poses: input checks, altitude case, the two models' solvers."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..dubins import (
    TWO_PI,
    WORDS,
    DubinsPath,
    check_rho,
    normalised_frame,
    shortest_normalised,
    word_domain_boundaries,
    words_core,
    words_normalised,
    words_normalised_array,
)
from .kernels import nb_pre_hit, nb_rv, nb_search, nb_shortest
from .model import (
    E_MAX_LOG10,
    E_MIN_LOG10,
    E_PER_DECADE,
    FLAT_DZ_M,
    MODELS,
    PRE_TURN_SAMPLES,
    Dubins3DPath,
    vertical_profile,
)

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
    rho, pm = check_rho(rho), _check_pitch(pitch_max)
    q0, q1 = _as_pose4(q0, "q0"), _as_pose4(q1, "q1")
    _, w = shortest_normalised((q0[0], q0[1], q0[3]), (q1[0], q1[1], q1[3]), rho)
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
        self.alpha, self.beta, self.D = normalised_frame((0.0, 0.0, q0[3]), self.p1, 1.0)
        self.h = abs(q1[2] - q0[2])

    def word_len(self, i: int, R: float) -> float:
        """Length (m) of word ``i`` at radius ``R``, nan if infeasible."""
        w = words_core(self.alpha, self.beta, self.D / R)[i]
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


def _e_grid(e_max: float, extra: Sequence[float] = (), per_decade: int = E_PER_DECADE) -> np.ndarray:
    hi = min(E_MAX_LOG10, math.log10(e_max))
    n = max(8, int(math.ceil((hi - E_MIN_LOG10) * per_decade)) + 1)
    e = np.logspace(E_MIN_LOG10, hi, n)
    lo_e, hi_e = e[0], e[-1]
    extra = [x for x in extra if lo_e < x < hi_e]
    return np.unique(np.concatenate([e, extra])) if extra else e



def _solve_vana_owen(q0, q1, rho, pm, case, e_max) -> Dubins3DPath:
    P = _Problem(q0, q1, rho, pm)
    # grid over R = rho (1 + e), plus the radii where words appear / vanish
    extra = []
    for dstar in word_domain_boundaries(P.alpha, P.beta):
        eb = P.D / (rho * dstar) - 1.0
        if eb > 0.0:
            extra += [eb * (1.0 - 1e-9), eb * (1.0 + 1e-9)]
    u = np.log(_e_grid(e_max, extra))
    fv, kind, uu, i, kk, sgn, ph, S = nb_search(
        u, P.alpha, P.beta, P.D, P.th0, P.p1[0], P.p1[1], P.p1[2], P.h, rho, pm, PRE_TURN_SAMPLES
    )
    if not math.isfinite(fv):  # pragma: no cover - LSL plus loops is always feasible
        raise RuntimeError(f"no feasible 3D Dubins path found between {q0} and {q1}")
    ee = math.exp(uu)
    RR = rho * (1.0 + ee)
    rv = nb_rv(rho, ee)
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
    # same arithmetic as the search (nb_pre_S / word_len, frame at the start position)
    th = P.th0 + sgn * phi
    w: tuple[float, float, float] | None
    if word is None:
        x = sgn * R * (math.sin(th) - math.sin(P.th0))
        y = -sgn * R * (math.cos(th) - math.cos(P.th0))
        i, w = shortest_normalised((x, y, th), P.p1, R)
    else:
        x = y = 0.0
        i = word
        w = words_normalised(P.alpha, P.beta, P.D / R)[i]
    assert w is not None
    prefix = sgn * (phi + TWO_PI * kk)
    hor = DubinsPath(
        (q0[0] + x, q0[1] + y, P.th0 + prefix), (q1[0], q1[1], q1[3]), R, WORDS[i],
        (w[0] * R, w[1] * R, w[2] * R),
    )
    prof = vertical_profile(S, P.h, rv, P.pm)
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
    w = words_normalised(*normalised_frame(p_start, p_end, R))[i]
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
    i, w = shortest_normalised((x, y, th), P.p1, R)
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
        L_R = RR * nb_shortest(P.alpha, P.beta, P.D / RR)
        if target <= L_R:
            break  # from here on plain words overshoot: use the radius search below
        kk = math.floor((target - L_R) / (TWO_PI * RR))
        for sgn in (1.0, -1.0):
            ph, run = nb_pre_hit(RR, sgn, (TWO_PI * kk) * RR, target, PRE_TURN_SAMPLES, P.th0, *P.p1)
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
    rho, pm = check_rho(rho), _check_pitch(pitch_max)
    q0, q1 = _as_pose4(q0, "q0"), _as_pose4(q1, "q1")
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    h = abs(q1[2] - q0[2])
    i_h, w = shortest_normalised((q0[0], q0[1], q0[3]), (q1[0], q1[1], q1[3]), rho)
    L_h = rho * sum(w)
    case = _case(h, L_h, rho, pm)

    if h <= FLAT_DZ_M:
        # level flight: the 2D Dubins path at the full turning rate
        return _build_flat_or_airplane(q0, q1, rho, pm, case, model, rho, i_h, 0.0)

    e_max = 10.0**E_MAX_LOG10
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
