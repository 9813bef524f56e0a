"""The D* Lite kernel: numba-compiled incremental search over the block store (Koenig & Likhachev 2002).

The optimised D* Lite of Koenig & Likhachev (AAAI 2002, Figure 4): a backward search
from the goal, the vehicle's voxel the moving start, ``km`` accumulating the heuristic
distance the start moved, keys ``(min(g, rhs) + h(start, s) + km, min(g, rhs))``.  The
graph is the A* kernel's (:mod:`.kernel`): the same 26-neighbourhood move tables and the
MovingAI no-corner-cutting rule (a move is legal when every voxel of its bounding box is
free), the same edge costs (``COST_DISTANCE``: the step length; ``COST_RISK``:
``L (1 + lam (E(u) + E(v)) / 2)``; ``COST_PAPER``: ``w_pot E(v) + w_dist L`` for the move
u -> v).  The heuristic is ``w *`` the obstacle-free 26-connected (octile) distance (metres;
``w = 1`` for the first two, ``w = w_dist`` for ``COST_PAPER``): every edge costs at least ``w``
times its length and the octile distance is a metric whose one-move distance is the move's
length, so the heuristic is consistent (the paper's eq. 23 heuristic is not, and D* Lite needs a
consistent one), and tighter than the Euclidean distance it replaced.

State ``g``, ``rhs`` (float64) and ``ver`` (uint32: the version of the node's live heap
entry, 0 = not in the queue) live in per-block slots allocated the first time the search
reaches a block (:func:`ftastar.search.kernel.neighbourhood_ready`, which also asks for the
field blocks of the neighbourhood); slots are never released, the driver fills new ones
with ``inf``.  The queue is an array binary heap with lazy deletion: an entry whose
version is not the node's current one is skipped.  A call returns ``ST_NEED_SLOTS`` /
``ST_NEED_FIELD`` before touching a node whose neighbourhood is not ready, ``ST_MORE``
after ``chunk`` expansions, ``ST_FOUND`` when the start is consistent and no queued key
is smaller than its key (a "no path" is ``ST_FOUND`` with ``g(start) = inf``).
"""

from __future__ import annotations

import os

import numpy as np
from numba import njit

from .. import numba_cache
from ..currents.sampling import NO_CURRENT
from ..numba_cache import key_cache_on_sources
from ..world import validity as V
from . import kernel as K

# this file inlines the A* kernel's compiled helpers and validity: key its cache on them and on itself
# (the list kernel.py registered for this directory, plus this file)
_DIR = os.path.dirname(os.path.abspath(__file__))
_KNOWN = [os.path.relpath(p, _DIR) for p in numba_cache._PACKAGES.get(_DIR, ())]
key_cache_on_sources(__file__, tuple(dict.fromkeys([*_KNOWN, "dstar_kernel.py"])))

#: Layout of the int64 counter vector of a D* Lite search.
C_SIZE, C_VERSION, C_EXPANDED, C_TOUCHED = 0, 1, 2, 3
N_COUNTERS = 4

INF = np.inf

#: Relative tolerance of the stop test: queued keys within it of the start's key are still processed.
TIE_TOL = 1e-9


@njit(cache=True, inline="always")
def _is_goal(gbox, gmask, x, y, z):
    """Whether tiled (x, y, z) is a goal voxel: inside the inclusive tiled box ``gbox`` and set in ``gmask``."""
    if x < gbox[0] or y < gbox[1] or z < gbox[2] or x > gbox[3] or y > gbox[4] or z > gbox[5]:
        return False
    gny = gbox[4] - gbox[1] + 1
    gnz = gbox[5] - gbox[2] + 1
    return gmask[((x - gbox[0]) * gny + (y - gbox[1])) * gnz + (z - gbox[2])] != 0


@njit(cache=True, inline="always")
def _decode(occ, node, bv):
    """(tiled x, y, z, block, local index) of a node id."""
    bx_, by_, bz_ = occ.block
    _, nby, nbz = occ.nblocks
    b = node // bv
    loc = node - b * bv
    lz = loc % bz_
    ly = (loc // bz_) % by_
    lx = loc // (bz_ * by_)
    bz = b % nbz
    by = (b // nbz) % nby
    bx = b // (nbz * nby)
    return bx * bx_ + lx, by * by_ + ly, bz * bz_ + lz, b, loc


@njit(cache=True, inline="always")
def heuristic(oc, hw, ax, ay, az, bx, by, bz):
    """``hw`` times the octile distance (metres) between two tiled voxels (``oc``: :func:`~.moves.octile_constants`)."""
    return hw * K._octile(abs(ax - bx), abs(ay - by), abs(az - bz), oc)


@njit(cache=True, inline="always")
def edge_cost(cost_mode, params, length, eu, ev):
    """Cost of the move u -> v of ``length`` metres (the A* kernel's cost models; E unit-free)."""
    if cost_mode == K.COST_DISTANCE:
        return length
    if cost_mode == K.COST_RISK:
        return length * (1.0 + params[K.P_LAMBDA] * 0.5 * (eu + ev))
    return params[K.P_W_POT] * ev + params[K.P_W_DIST] * length


@njit(cache=True, inline="always")
def _index(sslot, bv, b, loc):
    s = sslot[b]
    if s < 0:
        return -1
    return np.int64(s) * bv + loc


@njit(cache=True, inline="always")
def _less(a1, a2, b1, b2):
    return a1 < b1 or (a1 == b1 and a2 < b2)


@njit(cache=True)
def heap_push(hk1, hk2, hn, hv, cnt, k1, k2, node, ver):
    """Push (k1, k2, node, version) on the array heap; returns the (possibly grown) heap arrays."""
    size = cnt[C_SIZE]
    if size == hk1.shape[0]:
        n = 2 * size
        a = np.empty(n)
        a[:size] = hk1
        hk1 = a
        a = np.empty(n)
        a[:size] = hk2
        hk2 = a
        c = np.empty(n, dtype=np.int64)
        c[:size] = hn
        hn = c
        d = np.empty(n, dtype=np.uint32)
        d[:size] = hv
        hv = d
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if _less(k1, k2, hk1[p], hk2[p]):
            hk1[i] = hk1[p]
            hk2[i] = hk2[p]
            hn[i] = hn[p]
            hv[i] = hv[p]
            i = p
        else:
            break
    hk1[i] = k1
    hk2[i] = k2
    hn[i] = node
    hv[i] = ver
    cnt[C_SIZE] = size + 1
    return hk1, hk2, hn, hv


@njit(cache=True)
def seed_goals(occ, fld, use_field, cur, sslot, alloc, ver, rhs, goals, k0, start_t, oc, hw, hk1, hk2, hn, hv, cnt):
    """Seed goal voxels ``goals[k0:]`` (tiled, (K, 3)): rhs = 0, a new version, queued with key (h, 0).

    Returns ``(status, k, hk1, hk2, hn, hv)``: status 0 when every goal voxel is seeded, else
    :func:`ftastar.search.kernel.neighbourhood_ready`'s status for goal ``k`` (fill the field
    blocks or grow the slots, then call again from ``k`` with the new arrays).
    """
    bv = np.int64(occ.block[0] * occ.block[1] * occ.block[2])
    for k in range(k0, goals.shape[0]):
        x, y, z = goals[k, 0], goals[k, 1], goals[k, 2]
        st = K.neighbourhood_ready(occ, fld, use_field, cur, False, sslot, alloc, ver, x, y, z)
        if st != 0:
            return st, k, hk1, hk2, hn, hv
        b, loc = V.block_of(occ, x, y, z)
        gi = np.int64(sslot[b]) * bv + loc
        rhs[gi] = 0.0
        cnt[C_VERSION] += 1
        ver[gi] = cnt[C_VERSION]
        h = heuristic(oc, hw, start_t[0], start_t[1], start_t[2], x, y, z)
        hk1, hk2, hn, hv = heap_push(hk1, hk2, hn, hv, cnt, h, 0.0, b * bv + loc, ver[gi])
    return 0, goals.shape[0], hk1, hk2, hn, hv


@njit(cache=True)
def _pop(hk1, hk2, hn, hv, cnt):
    size = cnt[C_SIZE] - 1
    cnt[C_SIZE] = size
    if size <= 0:
        return
    k1 = hk1[size]
    k2 = hk2[size]
    n = hn[size]
    v = hv[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _less(hk1[c + 1], hk2[c + 1], hk1[c], hk2[c]):
            c += 1
        if _less(hk1[c], hk2[c], k1, k2):
            hk1[i] = hk1[c]
            hk2[i] = hk2[c]
            hn[i] = hn[c]
            hv[i] = hv[c]
            i = c
        else:
            break
    hk1[i] = k1
    hk2[i] = k2
    hn[i] = n
    hv[i] = v


@njit(cache=True)
def _field(fld, use_field, bv, b, loc):
    if not use_field:
        return 0.0
    return float(V.field_at_block(fld, bv, b, loc))


@njit(cache=True)
def compute_rhs(occ, fld, use_field, sslot, g, bv, deltas, lengths, boxmask, cost_mode, params, sx, sy, sz):
    """``min over legal moves s -> s' of c(s, s') + g(s')`` (inf when s is blocked or nothing is reached)."""
    if V.tiled_blocked(occ, sx, sy, sz):
        return INF
    free = V.free_mask27(occ, sx, sy, sz)
    sb, sl = V.block_of(occ, sx, sy, sz)
    es = -1.0
    best = INF
    for m in range(deltas.shape[0]):
        bm = boxmask[m]
        if (free & bm) != bm:
            continue
        tx = sx + deltas[m, 0]
        ty = sy + deltas[m, 1]
        tz = sz + deltas[m, 2]
        tb, tl = V.block_of(occ, tx, ty, tz)
        ti = _index(sslot, bv, tb, tl)
        if ti < 0:
            continue
        gt = g[ti]
        if gt == INF:
            continue
        if es < 0.0:
            es = _field(fld, use_field, bv, sb, sl)
        c = edge_cost(cost_mode, params, lengths[m], es, _field(fld, use_field, bv, tb, tl)) + gt
        if c < best:
            best = c
    return best


@njit(cache=True)
def _update_vertex(g, rhs, ver, i, node, k1, k2, hk1, hk2, hn, hv, cnt):
    """Queue the node with key (k1, k2) if inconsistent, else take it out of the queue."""
    if g[i] != rhs[i]:
        v = np.uint32(cnt[C_VERSION] % 4294967295 + 1)
        cnt[C_VERSION] = v
        ver[i] = v
        return heap_push(hk1, hk2, hn, hv, cnt, k1, k2, node, v)
    ver[i] = 0
    return hk1, hk2, hn, hv


@njit(cache=True)
def dstar_compute(occ, fld, use_field, sx, sy, sz, gbox, gmask, deltas, lengths, boxmask, cost_mode, params, oc, hw, km,
                  sslot, alloc, g, rhs, ver, hk1, hk2, hn, hv, cnt, max_expansions, chunk):
    """Run (a part of) ComputeShortestPath for the start at tiled (sx, sy, sz).

    The goal set is ``gbox`` (int64[6], tiled inclusive box) and ``gmask`` (uint8, C order over
    the box; a point goal is a one-voxel box with ``[1]``): every goal voxel keeps rhs = 0.

    Returns ``(status, hk1, hk2, hn, hv)``: ``ST_FOUND`` (done), ``ST_MORE`` (``chunk``
    expansions done, call again), ``ST_LIMIT`` (``cnt[C_EXPANDED] >= max_expansions``),
    ``ST_NEED_SLOTS`` / ``ST_NEED_FIELD`` (the top node's neighbourhood needs a search slot or
    a field block; nothing was popped).
    """
    bv = np.int64(occ.block[0] * occ.block[1] * occ.block[2])
    stop_at = cnt[C_EXPANDED] + chunk
    sb, sl = V.block_of(occ, sx, sy, sz)
    while True:
        # drop stale entries
        while cnt[C_SIZE] > 0:
            tb = hn[0] // bv
            ti = _index(sslot, bv, tb, hn[0] - tb * bv)
            if ti >= 0 and ver[ti] == hv[0]:
                break
            _pop(hk1, hk2, hn, hv, cnt)
        si = _index(sslot, bv, sb, sl)
        gs = g[si] if si >= 0 else INF
        rs = rhs[si] if si >= 0 else INF
        ms = min(gs, rs)
        ks1 = ms + km  # h(start, start) = 0
        # keys within rounding of the start's are processed too: g + h and c + g of the same vertex
        # differ in the last bits, and a tie left in the queue may sit on the start's path
        tol = TIE_TOL * max(1.0, abs(ks1)) if ks1 < INF else 0.0
        if cnt[C_SIZE] == 0 or not (hk1[0] <= ks1 + tol or rs > gs):
            return K.ST_FOUND, hk1, hk2, hn, hv
        if cnt[C_EXPANDED] >= max_expansions:
            return K.ST_LIMIT, hk1, hk2, hn, hv
        if cnt[C_EXPANDED] >= stop_at:
            return K.ST_MORE, hk1, hk2, hn, hv
        u = hn[0]
        ux, uy, uz, ub, ul = _decode(occ, u, bv)
        st = K.neighbourhood_ready(occ, fld, use_field, NO_CURRENT, False, sslot, alloc, ver, ux, uy, uz)
        if st != 0:
            return st, hk1, hk2, hn, hv
        ui = _index(sslot, bv, ub, ul)
        ko1 = hk1[0]
        ko2 = hk2[0]
        mu = min(g[ui], rhs[ui])
        kn1 = mu + heuristic(oc, hw, sx, sy, sz, ux, uy, uz) + km
        cnt[C_EXPANDED] += 1
        if _less(ko1, ko2, kn1, mu):
            _pop(hk1, hk2, hn, hv, cnt)
            hk1, hk2, hn, hv = _update_vertex(g, rhs, ver, ui, u, kn1, mu, hk1, hk2, hn, hv, cnt)
            continue
        _pop(hk1, hk2, hn, hv, cnt)
        ver[ui] = 0
        over = g[ui] > rhs[ui]
        g_old = g[ui]
        if over:
            g[ui] = rhs[ui]
        else:
            g[ui] = INF
        blocked_u = V.tiled_blocked(occ, ux, uy, uz)
        free = 0 if blocked_u else V.free_mask27(occ, ux, uy, uz)
        eu = _field(fld, use_field, bv, ub, ul)
        gu = g[ui]
        for m in range(deltas.shape[0] + 1):
            if m < deltas.shape[0]:
                bm = boxmask[m]
                if blocked_u or (free & bm) != bm:
                    continue
                # the move set is symmetric: p = u + delta_m is a predecessor (the move p -> u is -delta_m,
                # of the same length and bounding box)
                px = ux + deltas[m, 0]
                py = uy + deltas[m, 1]
                pz = uz + deltas[m, 2]
            else:
                if over:
                    break
                px, py, pz = ux, uy, uz  # underconsistent: u itself too
            if _is_goal(gbox, gmask, px, py, pz):
                continue
            pb, pl = V.block_of(occ, px, py, pz)
            p = pb * bv + pl
            pi = _index(sslot, bv, pb, pl)
            if over:
                c = edge_cost(cost_mode, params, lengths[m], _field(fld, use_field, bv, pb, pl), eu) + gu
                if c < rhs[pi]:
                    rhs[pi] = c
                else:
                    continue
            else:
                # only a predecessor whose rhs came through u (the same expression, so exactly equal) changes
                if m < deltas.shape[0] and g_old < INF and rhs[pi] != edge_cost(
                        cost_mode, params, lengths[m], _field(fld, use_field, bv, pb, pl), eu) + g_old:
                    continue
                rhs[pi] = compute_rhs(occ, fld, use_field, sslot, g, bv, deltas, lengths, boxmask, cost_mode, params,
                                      px, py, pz)
            mp = min(g[pi], rhs[pi])
            hk1, hk2, hn, hv = _update_vertex(g, rhs, ver, pi, p, mp + heuristic(oc, hw, sx, sy, sz, px, py, pz) + km,
                                              mp, hk1, hk2, hn, hv, cnt)


@njit(cache=True)
def dstar_update_box(occ, fld, use_field, sx, sy, sz, gbox, gmask, lo_t, hi_t, deltas, lengths, boxmask, cost_mode,
                     params, oc, hw, km, sslot, g, rhs, ver, hk1, hk2, hn, hv, cnt):
    """Re-evaluate rhs of every vertex with a search slot in the tiled box ``lo_t .. hi_t - 1`` and queue it.

    The box must cover the voxels whose edges changed (their predecessors included: one
    voxel around every changed voxel).  Returns the heap and the number of vertices updated.
    """
    bx_, by_, bz_ = occ.block
    bv = np.int64(bx_ * by_ * bz_)
    n = 0
    for bx in range(lo_t[0] // bx_, (hi_t[0] - 1) // bx_ + 1):
        for by in range(lo_t[1] // by_, (hi_t[1] - 1) // by_ + 1):
            for bz in range(lo_t[2] // bz_, (hi_t[2] - 1) // bz_ + 1):
                b = (bx * occ.nblocks[1] + by) * occ.nblocks[2] + bz
                if sslot[b] < 0:
                    continue
                base = np.int64(sslot[b]) * bv
                for x in range(max(lo_t[0], bx * bx_), min(hi_t[0], (bx + 1) * bx_)):
                    for y in range(max(lo_t[1], by * by_), min(hi_t[1], (by + 1) * by_)):
                        for z in range(max(lo_t[2], bz * bz_), min(hi_t[2], (bz + 1) * bz_)):
                            loc = ((x - bx * bx_) * by_ + (y - by * by_)) * bz_ + (z - bz * bz_)
                            node = b * bv + loc
                            i = base + loc
                            if _is_goal(gbox, gmask, x, y, z):
                                continue
                            r = compute_rhs(occ, fld, use_field, sslot, g, bv, deltas, lengths, boxmask, cost_mode,
                                            params, x, y, z)
                            if r == rhs[i] and (g[i] == r or ver[i] != 0):
                                continue
                            rhs[i] = r
                            n += 1
                            mp = min(g[i], r)
                            hk1, hk2, hn, hv = _update_vertex(g, rhs, ver, i, node,
                                                              mp + heuristic(oc, hw, sx, sy, sz, x, y, z) + km, mp,
                                                              hk1, hk2, hn, hv, cnt)
    return hk1, hk2, hn, hv, n


@njit(cache=True)
def dstar_path(occ, fld, use_field, sx, sy, sz, gbox, gmask, deltas, lengths, boxmask, cost_mode, params, sslot, g,
               rhs, max_len):
    """Tiled voxels from the start to the goal, each step to the successor minimising c + g; and the path's cost.

    Returns an empty path and ``inf`` when the start's rhs is infinite or the walk does not
    reach the goal within ``max_len`` steps (the optimised D* Lite stops with the start possibly
    overconsistent: its rhs is its cost to the goal, its successors' g are exact).
    """
    bv = np.int64(occ.block[0] * occ.block[1] * occ.block[2])
    out = np.empty((max_len + 1, 3), dtype=np.int64)
    x, y, z = sx, sy, sz
    sb, sl = V.block_of(occ, x, y, z)
    si = _index(sslot, bv, sb, sl)
    if si < 0 or rhs[si] == INF:
        return out[:0].copy(), INF
    n = 0
    cost = 0.0
    while True:
        out[n, 0] = x
        out[n, 1] = y
        out[n, 2] = z
        n += 1
        if _is_goal(gbox, gmask, x, y, z):
            return out[:n].copy(), cost
        if n > max_len:
            return out[:0].copy(), INF
        free = V.free_mask27(occ, x, y, z)
        b, loc = V.block_of(occ, x, y, z)
        es = _field(fld, use_field, bv, b, loc)
        best = INF
        best_c = INF
        bm_ = -1
        for m in range(deltas.shape[0]):
            bm = boxmask[m]
            if (free & bm) != bm:
                continue
            tb, tl = V.block_of(occ, x + deltas[m, 0], y + deltas[m, 1], z + deltas[m, 2])
            ti = _index(sslot, bv, tb, tl)
            if ti < 0 or g[ti] == INF:
                continue
            c = edge_cost(cost_mode, params, lengths[m], es, _field(fld, use_field, bv, tb, tl))
            if c + g[ti] < best:
                best = c + g[ti]
                best_c = c
                bm_ = m
        if bm_ < 0:
            return out[:0].copy(), INF
        cost += best_c
        x += deltas[bm_, 0]
        y += deltas[bm_, 1]
        z += deltas[bm_, 2]
