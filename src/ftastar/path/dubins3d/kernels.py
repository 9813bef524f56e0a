"""Compiled (numba) global search over the horizontal radius for the ``vana_owen`` model.

numba keys its cache on this file only: after editing :func:`ftastar.path.dubins.words_core` or the
constants imported from :mod:`.model`, delete ``src/ftastar/path/dubins3d/__pycache__/kernels.*``
(tests/test_dubins.py has a tripwire).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...numba_cache import key_cache_on_sources
from ..dubins import (
    TWO_PI,
    mod2pi,
    words_core,
)
from .model import PITCH_SLACK, PRE_TURN_STRIDE

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("kernels.py", "../dubins.py"))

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
def nb_rv(rho, e):
    return rho * (1.0 + e) / math.sqrt(e * (2.0 + e))


@njit(cache=True)
def nb_smin(h, Rv, pm):
    knee = 2.0 * Rv * (1.0 - math.cos(pm))
    if h >= knee:
        return 2.0 * Rv * math.sin(pm) + (h - knee) / math.tan(pm)
    return math.sqrt(max(h * (4.0 * Rv - h), 0.0))


@njit(cache=True)
def nb_vexact(h, Rv, pm):
    """3D length when the run is exactly s_min (climb at the limit / two arcs)."""
    knee = 2.0 * Rv * (1.0 - math.cos(pm))
    if h >= knee:
        return 2.0 * Rv * pm + (h - knee) / math.sin(pm)
    return 4.0 * Rv * math.asin(min(1.0, math.sqrt(h / (4.0 * Rv))))


@njit(cache=True)
def nb_vlen(S, h, Rv, pm):
    if not (S > 0.0):
        return math.inf
    l2 = S * S + h * (h - 4.0 * Rv)
    if l2 < 0.0:
        return math.inf
    l = math.sqrt(l2)
    a = 2.0 * math.atan(h / (S + l))
    if a > pm * (1.0 + PITCH_SLACK):
        return math.inf
    return 2.0 * Rv * min(a, pm) + l


@njit(cache=True)
def nb_shortest(alpha, beta, d):
    ws = words_core(alpha, beta, d)
    best = math.inf
    for i in range(6):
        n = ws[i][0] + ws[i][1] + ws[i][2]
        if n < best:
            best = n
    return best


@njit(cache=True)
def nb_branch_S(u, i, k, alpha, beta, D, rho):
    e = math.exp(u)
    R = rho * (1.0 + e)
    w = words_core(alpha, beta, D / R)[i]
    return R * (w[0] + w[1] + w[2]) + (TWO_PI * k) * R


@njit(cache=True)
def nb_branch_f(u, i, k, alpha, beta, D, rho, h, pm):
    e = math.exp(u)
    return nb_vlen(nb_branch_S(u, i, k, alpha, beta, D, rho), h, nb_rv(rho, e), pm)


@njit(cache=True)
def nb_branch_g(u, i, k, alpha, beta, D, rho, h, pm):
    e = math.exp(u)
    return nb_branch_S(u, i, k, alpha, beta, D, rho) - nb_smin(h, nb_rv(rho, e), pm)


@njit(cache=True)
def nb_branch_edge(u_bad, u_good, i, k, alpha, beta, D, rho, h, pm):
    """Feasibility boundary of a branch between an infeasible and a feasible radius."""
    gb = nb_branch_g(u_bad, i, k, alpha, beta, D, rho, h, pm)
    gg = nb_branch_g(u_good, i, k, alpha, beta, D, rho, h, pm)
    side = 0
    for _ in range(100):
        if abs(u_good - u_bad) <= 1e-14 * max(1.0, abs(u_good)):
            break
        m = 0.5 * (u_bad + u_good)
        if gb < 0.0 <= gg:  # regula falsi on the run deficit while it is continuous
            mf = u_good - gg * (u_good - u_bad) / (gg - gb)
            if min(u_bad, u_good) < mf < max(u_bad, u_good):
                m = mf
        gm = nb_branch_g(m, i, k, alpha, beta, D, rho, h, pm)
        if math.isfinite(nb_branch_f(m, i, k, alpha, beta, D, rho, h, pm)):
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
def nb_branch_golden(a, b, i, k, alpha, beta, D, rho, h, pm):
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c = b - g * (b - a)
    d = a + g * (b - a)
    fc = nb_branch_f(c, i, k, alpha, beta, D, rho, h, pm)
    fd = nb_branch_f(d, i, k, alpha, beta, D, rho, h, pm)
    for _ in range(80):
        if b - a <= 1e-13 * max(1.0, abs(a)):
            break
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = nb_branch_f(c, i, k, alpha, beta, D, rho, h, pm)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = nb_branch_f(d, i, k, alpha, beta, D, rho, h, pm)
    if fc < fd:
        return fc, c
    return fd, d


@njit(cache=True)
def nb_pre_S(R, phi, sgn, th0, x1, y1, th1):
    """Horizontal run of a pre-turn ``sgn * phi`` at radius R, then the shortest Dubins path."""
    th = th0 + sgn * phi
    x = sgn * R * (math.sin(th) - math.sin(th0))
    y = -sgn * R * (math.cos(th) - math.cos(th0))
    dx = x1 - x
    dy = y1 - y
    dist = math.hypot(dx, dy)
    chord = math.atan2(dy, dx) if dist > 0.0 else 0.0
    return R * (phi + nb_shortest(mod2pi(th - chord), mod2pi(th1 - chord), dist / R))


@njit(cache=True)
def nb_pre_hit(R, sgn, base, smin, M, th0, x1, y1, th1):
    """Smallest pre-turn whose run (+ ``base`` of loops) reaches ``smin``: (phi, run) or (-1, nan)."""
    a = 0.0
    ga = nb_pre_S(R, 0.0, sgn, th0, x1, y1, th1) + base - smin
    for m in range(1, M + 1):
        b = TWO_PI * m / M
        gb = nb_pre_S(R, b, sgn, th0, x1, y1, th1) + base - smin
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
                gm = nb_pre_S(R, mid, sgn, th0, x1, y1, th1) + base - smin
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
def nb_search(u, alpha, beta, D, th0, x1, y1, th1, h, rho, pm, M):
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
        Rv[j] = nb_rv(rho, e[j])
        smin[j] = nb_smin(h, Rv[j], pm)
        vex[j] = nb_vexact(h, Rv[j], pm)
    s = np.empty((6, N))
    k = np.zeros((6, N))
    V = np.empty((6, N))
    LR = np.full(N, math.inf)
    best = (math.inf, 0, 0.0, 0, 0.0, 1.0, 0.0, 0.0)
    for j in range(N):
        ws = words_core(alpha, beta, D / R[j])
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
            V[i, j] = nb_branch_f(u[j], i, kk, alpha, beta, D, rho, h, pm)
            if V[i, j] < best[0]:
                best = (V[i, j], 0, u[j], i, kk, 1.0, 0.0,
                        nb_branch_S(u[j], i, kk, alpha, beta, D, rho))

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
            f_lo = nb_vlen(s[i, max(j - 1, 0)] + (TWO_PI * kk) * R[max(j - 1, 0)], h, Rv[max(j - 1, 0)], pm)
            f_hi = nb_vlen(s[i, min(j + 1, N - 1)] + (TWO_PI * kk) * R[min(j + 1, N - 1)], h,
                            Rv[min(j + 1, N - 1)], pm)
            lo_edge = j > 0 and not math.isfinite(f_lo)
            hi_edge = j < N - 1 and not math.isfinite(f_hi)
            if lo_edge:
                lo = nb_branch_edge(u[j - 1], u[j], i, kk, alpha, beta, D, rho, h, pm)
                f_lo = nb_branch_f(lo, i, kk, alpha, beta, D, rho, h, pm)
            if hi_edge:
                hi = nb_branch_edge(u[j + 1], u[j], i, kk, alpha, beta, D, rho, h, pm)
                f_hi = nb_branch_f(hi, i, kk, alpha, beta, D, rho, h, pm)
            cands = ((lo_edge, lo, u[j]), (hi_edge, u[j], hi), (V[i, j] <= f_lo and V[i, j] <= f_hi, lo, hi))
            for c in range(3):
                use, a, b = cands[c]
                if not use or not (b > a):
                    continue
                fg, ug = nb_branch_golden(a, b, i, kk, alpha, beta, D, rho, h, pm)
                for fv, uv in ((fg, ug), (f_lo, lo), (f_hi, hi)):
                    if fv < best[0]:
                        best = (fv, 0, uv, i, kk, 1.0, 0.0, nb_branch_S(uv, i, kk, alpha, beta, D, rho))

    # (c) pre-turned paths, from the largest radius down while the bound allows;
    # a coarser radius step here, exact hits are refined below
    for j in range(N - 1, -1, -PRE_TURN_STRIDE):
        if vex[j] >= best[0]:
            break
        if not (LR[j] < smin[j]):
            continue
        kk = math.floor((smin[j] - LR[j]) / (TWO_PI * R[j]))
        exact = False
        for sgn in (1.0, -1.0):
            ph, run = nb_pre_hit(R[j], sgn, (TWO_PI * kk) * R[j], smin[j], M, th0, x1, y1, th1)
            if ph >= 0.0:
                val = nb_vlen(run, h, Rv[j], pm)
                if val < best[0]:
                    best = (val, 1, u[j], 0, kk, sgn, ph, run)
                if run - smin[j] <= 1e-9 * smin[j]:
                    exact = True
        if exact:
            # push R up to the largest radius that still allows an exact hit
            lo = u[j]
            hi = u[min(j + PRE_TURN_STRIDE, N - 1)]
            for _ in range(40):
                if hi - lo <= 1e-10 * max(1.0, abs(lo)):
                    break
                mid = 0.5 * (lo + hi)
                em = math.exp(mid)
                Rm = rho * (1.0 + em)
                rvm = nb_rv(rho, em)
                sm = nb_smin(h, rvm, pm)
                Lm = Rm * nb_shortest(alpha, beta, D / Rm)
                ok = False
                if Lm < sm:
                    km = math.floor((sm - Lm) / (TWO_PI * Rm))
                    for sgn in (1.0, -1.0):
                        ph, run = nb_pre_hit(Rm, sgn, (TWO_PI * km) * Rm, sm, M, th0, x1, y1, th1)
                        if ph >= 0.0 and run - sm <= 1e-9 * sm:
                            ok = True
                            val = nb_vlen(run, h, rvm, pm)
                            if val < best[0]:
                                best = (val, 1, mid, 0, km, sgn, ph, run)
                if ok:
                    lo = mid
                else:
                    hi = mid
            break
    return best
