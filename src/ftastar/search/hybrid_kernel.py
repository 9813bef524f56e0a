"""The Hybrid-A* kernel: a numba-compiled search over continuous vehicle states binned into cells.

A state is a pose ``(x, y, z, heading)`` (metres, radians) and a discrete
flight-path-angle level ``k`` (pitch ``k * dgamma``, ``|k| <= n_levels``), reached
from its parent by one *motion primitive*: a curve of 3D arc length ``L`` along
which the heading changes at the constant rate ``omega`` (rad per metre of 3D arc)
and the pitch at the constant rate ``q`` (from level ``k`` to ``k + dk``).  Its 3D
curvature is ``sqrt(omega^2 cos^2(pitch) + q^2) <= sqrt(omega^2 + q^2) = 1 / rho``
for a full turn (``omega = sqrt(rho^-2 - q^2)``), so every chain of primitives has
curvature <= 1 / rho, ``|pitch| <= pitch_max`` and a continuous tangent (heading and
pitch continuous).  Positions along a primitive are in closed form
(``cos(pitch) cos(heading)`` is a sum of two cosines of linear functions).

Each primitive is sampled every ``L / n_sub`` metres and every chord is checked
with the exact supercover traversal (:func:`ftastar.world.validity.segment_free`);
the chord of an arc of radius ``rho`` strays ``step^2 / (8 rho)`` from it, far
inside the inflation margin.  Its cost is ``sum(ds * (1 + lam * E(midpoint)))``
with ``E`` the unit safety field read from the world's blocks (the risk form of
docs/decisions.md D11); a field block that is not filled yet stops the call with
``ST_NEED_FIELD`` before anything is popped, exactly like the grid kernel.

Cells: a state's cell is (its position's cell of ``cell`` metres, its heading bin,
its pitch level); the cell keeps one state (Hybrid A*'s pruning), replaced when a
cheaper one arrives while it is open.  Cells are found through an open-addressing
hash table, so memory grows with the states created, never with volume x headings
x pitches.  When the arrays are full the kernel returns ``ST_NEED_SPACE`` and the
driver grows them (:func:`grow_hash`).

Heuristic: ``max(h_holonomic, h_dubins)``.  ``h_dubins`` is the 3D length bound
``max(sqrt(L_h^2 + dz^2), |dz| / sin(pitch_max))`` with ``L_h`` the planar Dubins
distance at radius ``rho cos^2(pitch_max)`` (the smallest horizontal radius of a
curve of 3D curvature <= 1 / rho and |pitch| <= pitch_max) to the goal pose, or to
the goal point when its heading is free; both lengths are lower bounds of the
cost (``E >= 0``).  ``h_holonomic`` is :mod:`.holonomic`'s obstacle-aware bound.

Analytic expansion: when a level state that faces the goal (within 90 degrees)
is popped, the straight line to the goal is free, and ``shot_every`` expansions
have passed since the last try (``shot_near`` within ``shot_radius`` of the goal, growing by
``shot_near`` every ``SHOT_BACKOFF_FAILS`` failed shots in a row, up to ``shot_every``),
the kernel returns ``ST_SHOT`` with the state; the driver tries a 3D
Dubins (Vana-Owen) curve to the goal pose.  A collision-free shot whose total
cost is at most the popped key ends the search; a dearer one becomes the
incumbent ``geo[G_BEST]``, and the search goes on until the smallest key reaches
it (``ST_BEST``).  A state whose shot was tried is then expanded normally.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..numba_cache import key_cache_on_sources
from ..path.dubins import mod2pi, words_core
from ..world import validity as V
from .holonomic import holonomic_at

key_cache_on_sources(__file__, ("hybrid_kernel.py", "holonomic.py", "../world/validity.py", "../path/dubins.py"))

#: Return status of :func:`hybrid_kernel`.
ST_NO_PATH, ST_LIMIT, ST_MORE, ST_NEED_FIELD, ST_NEED_SPACE, ST_SHOT, ST_BEST = 0, -1, 2, 3, 4, 5, 6

#: Layout of the int64 counter vector kept between the calls of one query.
C_HEAP, C_STATES, C_EXPANDED, C_LAST_SHOT, C_SHOT_TRIED, C_SHOTS, C_REPLACED, C_SHOT_FAILS = 0, 1, 2, 3, 4, 5, 6, 7
N_COUNTERS = 8
#: Near the goal the interval between shots grows by ``shot_near`` every this many failed shots in a
#: row (up to ``shot_every``): a blocked approach does not spend the search on shots that keep failing.
SHOT_BACKOFF_FAILS = 8

#: Layout of the float64 geometry vector ``geo``.
(G_LEN, G_DGAMMA, G_RH2, G_SINPM, G_GX, G_GY, G_GZ, G_GHEAD, G_HW, G_LAM, G_SHOT_R, G_BEST) = range(12)
N_GEO = 12

#: Layout of the int64 lattice vector ``lat``.
(L_NSUB, L_NHEAD, L_NLEV, L_NCX, L_NCY, L_NCZ, L_SHOT_EVERY, L_USE_FIELD, L_USE_H1, L_SHOT_NEAR) = range(10)
N_LAT = 10

_EMPTY_KEY = -1


@njit(cache=True, inline="always")
def _sinc(u):
    if abs(u) < 1e-4:
        return 1.0 - u * u / 6.0
    return math.sin(u) / u


@njit(cache=True, inline="always")
def pose_on_primitive(x0, y0, z0, h0, p0, omega, q, s):
    """Pose after 3D arc length ``s`` of a primitive from (x0, y0, z0, heading h0, pitch p0)."""
    a1, b1 = h0 + p0, omega + q
    a2, b2 = h0 - p0, omega - q
    hx = 0.5 * s * (math.cos(a1 + 0.5 * b1 * s) * _sinc(0.5 * b1 * s)
                    + math.cos(a2 + 0.5 * b2 * s) * _sinc(0.5 * b2 * s))
    hy = 0.5 * s * (math.sin(a1 + 0.5 * b1 * s) * _sinc(0.5 * b1 * s)
                    + math.sin(a2 + 0.5 * b2 * s) * _sinc(0.5 * b2 * s))
    hz = s * math.sin(p0 + 0.5 * q * s) * _sinc(0.5 * q * s)
    return x0 + hx, y0 + hy, z0 + hz, h0 + omega * s, p0 + q * s


@njit(cache=True)
def primitive_samples(x0, y0, z0, h0, p0, omega, q, length, n_sub):
    """(n_sub + 1, 5) samples ``x, y, z, heading, pitch`` along one primitive (row 0 = its start)."""
    out = np.empty((n_sub + 1, 5))
    for i in range(n_sub + 1):
        s = length * i / n_sub
        x, y, z, h, p = pose_on_primitive(x0, y0, z0, h0, p0, omega, q, s)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = x, y, z, h, p
    return out


@njit(cache=True, inline="always")
def planar_to_point_bound(x, y, h, gx, gy, R):
    """Lower bound of the planar curvature-bounded (radius R) length from pose (x, y, h) to point (gx, gy).

    Outside both turning circles the shortest path is a turn and a straight line (CS); its
    length is exact there.  Inside one circle the Euclidean distance is returned.
    """
    dx, dy = gx - x, gy - y
    c, s = math.cos(h), math.sin(h)
    u = c * dx + s * dy
    v = -s * dx + c * dy
    d = math.hypot(u, v)
    best = np.inf
    for side in (1.0, -1.0):
        vv = side * v  # mirror the right turn onto the left one
        wx, wy = u, vv - R
        dc = math.hypot(wx, wy)
        if dc < R:
            return d
        t = math.atan2(wy, wx) - math.acos(min(1.0, R / dc))
        phi = mod2pi(t + 0.5 * math.pi)
        length = R * phi + math.sqrt(max(dc * dc - R * R, 0.0))
        if length < best:
            best = length
    return best


@njit(cache=True, inline="always")
def dubins_bound(x, y, z, h, geo):
    """``h_dubins`` of the module docstring at pose (x, y, z, h), metres."""
    gx, gy, gz = geo[G_GX], geo[G_GY], geo[G_GZ]
    R = geo[G_RH2]
    gh = geo[G_GHEAD]
    if gh != gh:  # goal heading free
        lh = planar_to_point_bound(x, y, h, gx, gy, R)
    else:
        dx, dy = gx - x, gy - y
        d = math.hypot(dx, dy) / R
        th = math.atan2(dy, dx) if d > 0.0 else 0.0
        w = words_core(mod2pi(h - th), mod2pi(gh - th), d)
        lh = np.inf
        for i in range(6):
            n = w[i][0] + w[i][1] + w[i][2]
            if n < lh:
                lh = n
        lh *= R
    dz = abs(gz - z)
    out = math.sqrt(lh * lh + dz * dz)
    if geo[G_SINPM] > 0.0:
        out = max(out, dz / geo[G_SINPM])
    return out


@njit(cache=True, inline="always")
def _heuristic(x, y, z, h, geo, lat, hdist, hcorr, horg, hcell):
    v = dubins_bound(x, y, z, h, geo)
    if lat[L_USE_H1]:
        v = max(v, holonomic_at(hdist, horg, hcell, hcorr, x, y, z))
    return v


@njit(cache=True, inline="always")
def cell_key(x, y, z, h, k, origin, cell, lat):
    """Hash key of the cell of a state (position cell, heading bin, pitch level)."""
    nh = lat[L_NHEAD]
    i = np.int64((x - origin[0]) / cell[0])
    j = np.int64((y - origin[1]) / cell[1])
    m = np.int64((z - origin[2]) / cell[2])
    b = np.int64(math.floor(mod2pi(h) / (2.0 * math.pi) * nh + 0.5)) % nh
    return ((((i * lat[L_NCY] + j) * lat[L_NCZ] + m) * nh + b) * lat[L_NLEV]) + k


@njit(cache=True, inline="always")
def _mix(key):
    z = np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)
    return np.int64(z >> np.uint64(17))


@njit(cache=True)
def hash_find(hkeys, hvals, key):
    """State index stored for ``key`` or -1."""
    mask = hkeys.shape[0] - 1
    i = _mix(key) & mask
    while True:
        k = hkeys[i]
        if k == key:
            return hvals[i]
        if k == _EMPTY_KEY:
            return -1
        i = (i + 1) & mask


@njit(cache=True)
def hash_insert(hkeys, hvals, key, val):
    mask = hkeys.shape[0] - 1
    i = _mix(key) & mask
    while hkeys[i] != _EMPTY_KEY and hkeys[i] != key:
        i = (i + 1) & mask
    hkeys[i] = key
    hvals[i] = val


@njit(cache=True)
def grow_hash(hkeys, hvals, size):
    """A rehashed table of ``size`` (a power of two) slots holding the same entries."""
    nk = np.full(size, _EMPTY_KEY, dtype=np.int64)
    nv = np.empty(size, dtype=np.int32)
    for i in range(hkeys.shape[0]):
        if hkeys[i] != _EMPTY_KEY:
            hash_insert(nk, nv, hkeys[i], hvals[i])
    return nk, nv


@njit(cache=True, inline="always")
def _push(hk, hn, size, f, v):
    j = size
    while j > 0:
        p = (j - 1) // 2
        if hk[p] <= f:
            break
        hk[j], hn[j] = hk[p], hn[p]
        j = p
    hk[j], hn[j] = f, v
    return size + 1


@njit(cache=True, inline="always")
def _pop(hk, hn, size):
    size -= 1
    lk, ln = hk[size], hn[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and hk[c + 1] < hk[c]:
            c += 1
        if hk[c] < lk:
            hk[i], hn[i] = hk[c], hn[c]
            i = c
        else:
            break
    if size > 0:
        hk[i], hn[i] = lk, ln
    return size


@njit(cache=True)
def seed_states(sx, sy, sz, sh, sk, sg, spar, sprim, sclosed, hkeys, hvals, hk, hn, cnt,
                start, headings, zero_level, origin, cell, geo, lat, hdist, hcorr, horg, hcell):
    """Put the start states (one per heading in ``headings``) into a fresh query."""
    n = 0
    size = 0
    for a in range(headings.shape[0]):
        h = headings[a]
        key = cell_key(start[0], start[1], start[2], h, zero_level, origin, cell, lat)
        if hash_find(hkeys, hvals, key) >= 0:
            continue
        sx[n], sy[n], sz[n], sh[n] = start[0], start[1], start[2], h
        sk[n] = zero_level
        sg[n] = 0.0
        spar[n] = -1
        sprim[n] = -1
        sclosed[n] = 0
        hash_insert(hkeys, hvals, key, n)
        size = _push(hk, hn, size, geo[G_HW] * _heuristic(start[0], start[1], start[2], h, geo, lat, hdist, hcorr, horg,
                                                           hcell), n)
        n += 1
    cnt[C_HEAP] = size
    cnt[C_STATES] = n
    cnt[C_SHOT_TRIED] = -1
    cnt[C_LAST_SHOT] = -(1 << 40)  # the first level state facing the goal tries at once


@njit(cache=True)
def hybrid_kernel(occ, fld, prims, sx, sy, sz, sh, sk, sg, spar, sprim, sclosed, hkeys, hvals, hk, hn, cnt,
                  origin, cell, geo, lat, hdist, hcorr, horg, hcell, limit, chunk):
    """Run (a part of) one query; returns (status, state index).

    ``prims[level, p] = (omega, q, next level, valid)``: the primitives from each
    pitch level.  Arrays and counters persist between calls; see the module docstring
    for the statuses.  ``ST_SHOT`` returns the state to try; the next call expands it.
    """
    length = geo[G_LEN]
    n_sub = lat[L_NSUB]
    npr = prims.shape[1]
    lam = geo[G_LAM]
    use_field = lat[L_USE_FIELD] != 0
    zero_level = (lat[L_NLEV] - 1) // 2
    gx, gy, gz = geo[G_GX], geo[G_GY], geo[G_GZ]
    goal = np.array([gx, gy, gz])
    pa = np.empty(3)
    pb = np.empty(3)
    buf = np.empty((npr, 6))  # x, y, z, heading, cost, valid of each successor
    bx_, by_, bz_ = occ.block
    bv = bx_ * by_ * bz_
    ds = length / n_sub
    start_exp = cnt[C_EXPANDED]
    while True:
        size = cnt[C_HEAP]
        if size == 0:
            return ST_NO_PATH, -1
        if cnt[C_EXPANDED] - start_exp >= chunk:
            return ST_MORE, -1
        u = hn[0]
        if sclosed[u]:
            cnt[C_HEAP] = _pop(hk, hn, size)
            continue
        if hk[0] >= geo[G_BEST]:
            return ST_BEST, -1
        if cnt[C_EXPANDED] >= limit:
            return ST_LIMIT, -1
        x0, y0, z0, h0 = sx[u], sy[u], sz[u], sh[u]
        k0 = np.int64(sk[u])
        if k0 == zero_level and cnt[C_SHOT_TRIED] != u:
            d = math.sqrt((gx - x0) ** 2 + (gy - y0) ** 2 + (gz - z0) ** 2)
            since = cnt[C_EXPANDED] - cnt[C_LAST_SHOT]
            facing = math.cos(h0) * (gx - x0) + math.sin(h0) * (gy - y0) >= 0.0
            near_every = min(lat[L_SHOT_EVERY], lat[L_SHOT_NEAR] * (1 + cnt[C_SHOT_FAILS] // SHOT_BACKOFF_FAILS))
            if facing and (since >= lat[L_SHOT_EVERY] or (d <= geo[G_SHOT_R] and since >= near_every)):
                pa[0], pa[1], pa[2] = x0, y0, z0
                if V.segment_free(occ, pa, goal):
                    cnt[C_SHOT_TRIED] = u
                    cnt[C_LAST_SHOT] = cnt[C_EXPANDED]
                    cnt[C_SHOTS] += 1
                    return ST_SHOT, u
        if cnt[C_STATES] + npr > sx.shape[0] or size + npr > hk.shape[0] or 2 * (cnt[C_STATES] + npr) > hkeys.shape[0]:
            return ST_NEED_SPACE, -1
        # phase 1: every successor, nothing committed (a missing field block leaves the query untouched)
        p0 = (k0 - zero_level) * geo[G_DGAMMA]
        for p in range(npr):
            buf[p, 5] = 0.0
            if prims[k0, p, 3] == 0.0:
                continue
            omega, q = prims[k0, p, 0], prims[k0, p, 1]
            ax, ay, az = x0, y0, z0
            cost = 0.0
            ok = True
            for i in range(1, n_sub + 1):
                bxp, byp, bzp, _, _ = pose_on_primitive(x0, y0, z0, h0, p0, omega, q, ds * i)
                pa[0], pa[1], pa[2] = ax, ay, az
                pb[0], pb[1], pb[2] = bxp, byp, bzp
                if not V.segment_free(occ, pa, pb):
                    ok = False
                    break
                e = 0.0
                if use_field:
                    mi = int(math.floor((0.5 * (ax + bxp) - occ.origin[0]) / occ.resolution[0]))
                    mj = int(math.floor((0.5 * (ay + byp) - occ.origin[1]) / occ.resolution[1]))
                    mk = int(math.floor((0.5 * (az + bzp) - occ.origin[2]) / occ.resolution[2]))
                    b, loc = V.block_of(occ, mi + 1, mj + 1, mk + 1)
                    e = float(V.field_at_block(fld, bv, b, loc))
                cost += ds * (1.0 + lam * e)
                ax, ay, az = bxp, byp, bzp
            if not ok:
                continue
            x1, y1, z1, h1, _ = pose_on_primitive(x0, y0, z0, h0, p0, omega, q, length)
            buf[p, 0], buf[p, 1], buf[p, 2], buf[p, 3] = x1, y1, z1, h1
            buf[p, 4] = cost
            buf[p, 5] = 1.0
        if use_field and fld.need[0] > 0:
            return ST_NEED_FIELD, -1
        # phase 2: expand u
        size = _pop(hk, hn, size)
        sclosed[u] = 1
        cnt[C_EXPANDED] += 1
        g0 = sg[u]
        for p in range(npr):
            if buf[p, 5] == 0.0:
                continue
            x1, y1, z1, h1 = buf[p, 0], buf[p, 1], buf[p, 2], buf[p, 3]
            k1 = np.int64(prims[k0, p, 2])
            g1 = g0 + buf[p, 4]
            key = cell_key(x1, y1, z1, h1, k1, origin, cell, lat)
            j = hash_find(hkeys, hvals, key)
            if j >= 0:
                if sclosed[j] or g1 >= sg[j]:
                    continue
                cnt[C_REPLACED] += 1
            else:
                j = cnt[C_STATES]
                cnt[C_STATES] = j + 1
                hash_insert(hkeys, hvals, key, j)
                sclosed[j] = 0
            sx[j], sy[j], sz[j], sh[j] = x1, y1, z1, h1
            sk[j] = k1
            sg[j] = g1
            spar[j] = u
            sprim[j] = p
            f = g1 + geo[G_HW] * _heuristic(x1, y1, z1, h1, geo, lat, hdist, hcorr, horg, hcell)
            if f < np.inf:
                size = _push(hk, hn, size, f, j)
        cnt[C_HEAP] = size
