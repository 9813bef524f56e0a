"""The A* kernel: numba-compiled, over the block store, lazy binary heap.

One loop serves every grid planner; what varies is the *cost model* (how an
edge adds to G) and the *heuristic* (how H is formed), chosen by integer codes
and a small parameter vector -- the seam through which FT-A* plugs in:

``COST_DISTANCE``  edge = metric step length (classic A*, paper §3.1).
``COST_RISK``      edge = length * (1 + lam * (E[u] + E[v]) / 2)   (risk-weighted,
                   optimal for its cost with an admissible heuristic).
``COST_PAPER``     edge = w_pot * E[v] + w_dist * length            (paper eq. 20),
                   H = alpha(omega) (E[v] + E_goal)/2 + beta(omega) D_euclid  (eq. 23-26).
``COST_TRAVEL``    edge = min over speed levels i of P_i * length / g_i * (1 + lam (E[u] + E[v]) / 2),
                   g_i the ground speed along the edge at through-water speed V_i in the current
                   (the mean of the end voxels' samples at the time the search reaches u):
                   g = c.e + sqrt(V^2 - |c - (c.e) e|^2), the edge impossible when the root is
                   imaginary or g <= 0.  P_i = 1 gives travel time (s), P_i = power (W) energy (J);
                   H = the least cost of any obstacle-free sequence of moves to the goal when
                   each move m costs its lower bound k_m (its cheapest level in the most
                   favourable current the field can have): the linear programme's value is the
                   gauge of the polytope conv{0, delta_m / k_m}, max over its facets of
                   a_f . (goal - x).  Each edge costs >= k_m, so H is admissible and consistent
                   (a gauge is subadditive); without a current it is octile distance / V.
                   Each node also keeps its arrival time (s after departure).

Moves obey the MovingAI "no corner cutting" rule: a move is legal only if every
voxel of the bounding box of its two end voxels is free.  The kernel reads the
27-neighbourhood of the expanded voxel once into a bit mask; legality of each
move is then a single mask test.

The world is read through the block store (:mod:`ftastar.world.store`): a node is
``block id * BV + index in the block``; occupancy, field and search state (g,
stamp, parent) live in per-block slots.  A search slot is allocated the first
time the search reaches a block (its stamps zeroed, 4096 cells for a 16^3
block); a query increments a generation counter instead of clearing them:
``stamp == 2*gen`` means "opened in this query", ``2*gen + 1`` "closed".  A node
whose 27-neighbourhood stays inside its block (most of them) reads its
neighbours at fixed offsets; one on a block face looks every neighbour up.
Before a node on a block face is expanded, every block of its neighbourhood
must have a search slot and, for a field cost, a filled field block: when one is
missing the kernel returns ``ST_NEED_FIELD`` (the block recorded in ``need``) or
``ST_NEED_SLOTS`` (no free slot), the driver fills or grows, and the query
resumes exactly where it stopped (nothing was popped).  The dense world is the
one-block case.

A query runs in calls of at most ``chunk`` expansions, its heap and counters kept
in arrays between them, so that the Python driver (:mod:`.space`) can let a
pending Ctrl-C or SIGTERM through between calls: compiled code never sees it.

Segment and point validity live in :mod:`ftastar.world.validity`; the kernel
reads the same :class:`~ftastar.world.validity.Occupancy` object.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..currents.sampling import current_at_block, request_block
from ..numba_cache import key_cache_on_sources
from ..world import validity as V
from .moves import move_tables, octile_constants  # noqa: F401  (re-exported: the move tables live there)

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("kernel.py", "../world/validity.py", "../currents/sampling.py",
                                 "../currents/base.py"))

COST_DISTANCE = 0
COST_RISK = 1
COST_PAPER = 2
COST_TRAVEL = 3

HEUR_OCTILE = 0
HEUR_EUCLIDEAN = 1
HEUR_ZERO = 2

# Layout of the cost parameter vector for COST_PAPER (see fields.weights).
P_W_POT, P_W_DIST = 0, 1
P_A_NEAR, P_A_FAR, P_A_LO, P_A_HI = 2, 3, 4, 5
P_B_NEAR, P_B_FAR, P_B_LO, P_B_HI = 6, 7, 8, 9
P_DMAX, P_EGOAL = 10, 11
P_LAMBDA = 0  # COST_RISK and COST_TRAVEL: lam
# COST_TRAVEL: [lam, h_per_m, n_levels, V_0 .. V_{n-1} (m/s), P_0 .. P_{n-1} (cost per second),
#               n_facets, a_1 (3 values, cost per metre) .. a_nf]: H = max_f a_f . (goal - x);
#               n_facets = 0: H = h_per_m * octile distance
P_T_HSCALE, P_T_NLEV, P_T_LEVELS = 1, 2, 3


@njit(cache=True, inline="always")
def _octile(ax, ay, az, oc):
    """Exact obstacle-free 26-connected distance for voxel deltas (ax, ay, az) >= 0.

    ``oc`` = :func:`octile_constants`: three-axis steps for the smallest count,
    two-axis steps over the two largest-count axes, one-axis steps for the rest.
    """
    # c0 <= c1 <= c2 with their axes i0, i1, i2
    c0, c1, c2 = ax, ay, az
    i0, i1, i2 = 0, 1, 2
    if c0 > c1:
        c0, c1 = c1, c0
        i0, i1 = i1, i0
    if c1 > c2:
        c1, c2 = c2, c1
        i1, i2 = i2, i1
    if c0 > c1:
        c0, c1 = c1, c0
        i0, i1 = i1, i0
    # the two-axis step spans the axes other than i0: oc[1 + i0]
    return c0 * oc[0] + (c1 - c0) * oc[1 + i0] + (c2 - c1) * oc[4 + i2]


@njit(cache=True, inline="always")
def _ramp(w, near, far, lo, hi):
    """Continuous piecewise-linear schedule: ``near`` for w <= lo, ``far`` for w >= hi."""
    if w <= lo:
        return near
    if w >= hi:
        return far
    return near + (far - near) * (w - lo) / (hi - lo)


@njit(cache=True, inline="always")
def _polytope_gauge(x, y, z, gb, res, params, g0):
    """max over facets of min over the goal box b of a_f . (b - x): the least cost of the move LP (see COST_TRAVEL).

    For a one-voxel box this is the gauge a_f . (goal - x) itself; for a larger box it is a max
    of affine functions of x whose slopes are facets, so it stays consistent (and admissible:
    min over b of a max is at least the max of the mins).
    """
    best = 0.0
    for f in range(int(params[g0])):
        k = g0 + 1 + 3 * f
        bx = gb[0] if params[k] >= 0.0 else gb[3]
        by = gb[1] if params[k + 1] >= 0.0 else gb[4]
        bz = gb[2] if params[k + 2] >= 0.0 else gb[5]
        dx = (bx - x) * res[0]
        dy = (by - y) * res[1]
        dz = (bz - z) * res[2]
        v = params[k] * dx + params[k + 1] * dy + params[k + 2] * dz
        if v > best:
            best = v
    return best


@njit(cache=True, inline="always")
def _box_gap(x, lo, hi):
    """Voxel count from x to the interval [lo, hi] (0 inside): |x - g| for a one-voxel goal."""
    if x < lo:
        return lo - x
    if x > hi:
        return x - hi
    return 0


@njit(cache=True, inline="always")
def _heuristic(x, y, z, gb, res, oc, heur_mode, cost_mode, params, e_v):
    """H of node (x, y, z) towards the goal box ``gb`` = [lo_x, lo_y, lo_z, hi_x, hi_y, hi_z] (tiled, inclusive).

    Every distance is taken per axis to the box (min over the box of a metric monotone in each
    axis' gap), so H is a consistent lower bound of the cost to any goal voxel in the box; a point
    goal is the one-voxel box and gives the same numbers as before goal sets.
    """
    ax = _box_gap(x, gb[0], gb[3])
    ay = _box_gap(y, gb[1], gb[4])
    az = _box_gap(z, gb[2], gb[5])
    if cost_mode == COST_PAPER:
        dx = ax * res[0]
        dy = ay * res[1]
        dz = az * res[2]
        d = np.sqrt(dx * dx + dy * dy + dz * dz)
        w = d / params[P_DMAX] if params[P_DMAX] > 0 else 0.0
        alpha = _ramp(w, params[P_A_NEAR], params[P_A_FAR], params[P_A_LO], params[P_A_HI])
        beta = _ramp(w, params[P_B_NEAR], params[P_B_FAR], params[P_B_LO], params[P_B_HI])
        return alpha * 0.5 * (e_v + params[P_EGOAL]) + beta * d
    scale = 1.0
    if cost_mode == COST_TRAVEL:
        if heur_mode == HEUR_ZERO:
            return 0.0
        scale = params[P_T_HSCALE]
        g0 = P_T_LEVELS + 2 * int(params[P_T_NLEV])
        if params[g0] > 0:
            return _polytope_gauge(x, y, z, gb, res, params, g0)
    if heur_mode == HEUR_OCTILE:
        return scale * _octile(ax, ay, az, oc)
    if heur_mode == HEUR_EUCLIDEAN:
        dx = ax * res[0]
        dy = ay * res[1]
        dz = az * res[2]
        return scale * np.sqrt(dx * dx + dy * dy + dz * dz)
    return 0.0


#: Ties in f go to the larger g (deeper node), folded into the key: key = f - TIE * g.
#: At f ~ 1e3 m float64 resolves 1e-13, so the tie-break is exact while it shifts
#: the order of entries whose f differ by less than TIE * g ~ 1e-9 m only.
TIE = 1e-12


@njit(cache=True, inline="always")
def _travel(cx, cy, cz, dx, dy, dz, length, params, n_lev):
    """(cost, time) of an edge (dx, dy, dz) metres in the current c (m/s), cheapest speed level.

    Time is ``-1`` when no level can make way along the edge.
    """
    ex = dx / length
    ey = dy / length
    ez = dz / length
    ce = cx * ex + cy * ey + cz * ez
    px = cx - ce * ex
    py = cy - ce * ey
    pz = cz - ce * ez
    perp2 = px * px + py * py + pz * pz
    best = np.inf
    best_t = -1.0
    for i in range(n_lev):
        v = params[P_T_LEVELS + i]
        disc = v * v - perp2
        if disc <= 0.0:
            continue
        gs = ce + np.sqrt(disc)
        if gs <= 1e-9:
            continue
        t = length / gs
        c = params[P_T_LEVELS + n_lev + i] * t
        if c < best:
            best = c
            best_t = t
    return best, best_t


@njit(cache=True)
def _grow(a, n):
    b = np.empty(n, dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


#: Return status of one :func:`astar_kernel` call.
ST_FOUND, ST_NO_PATH, ST_LIMIT, ST_MORE, ST_NEED_FIELD, ST_NEED_SLOTS, ST_NEED_CURRENT = 1, 0, -1, 2, 3, 4, 5

#: Layout of the int64 search-state vector kept between the calls of one query
#: (``S_GOAL``: the goal voxel the search ended on, a node id; -1 until found).
S_SIZE, S_EXPANDED, S_STARTED, S_GOAL = 0, 1, 2, 3
N_STATE = 4

#: Layout of the int64 slot-allocation vector: slots in use, slots allocated.
A_USED, A_CAP = 0, 1


@njit(cache=True)
def alloc_slot(sslot, alloc, stamp, bv, b):
    """Give block ``b`` a search slot (stamps zeroed); False if none is free."""
    if sslot[b] >= 0:
        return True
    n = alloc[A_USED]
    if n >= alloc[A_CAP]:
        return False
    sslot[b] = n
    alloc[A_USED] = n + 1
    base = np.int64(n) * bv
    for c in range(bv):
        stamp[base + c] = 0
    return True


@njit(cache=True, inline="always")
def _tiled_coords(occ, node, bv):
    """Tiled coordinates and block of a node id (block * BV + local index)."""
    bx_, by_, bz_ = occ.block
    _, nby, nbz = occ.nblocks
    b = node // bv
    loc = node - b * bv
    bz = b % nbz
    by = (b // nbz) % nby
    bx = b // (nbz * nby)
    lz = loc % bz_
    ly = (loc // bz_) % by_
    lx = loc // (bz_ * by_)
    return bx * bx_ + lx, by * by_ + ly, bz * bz_ + lz, b, loc, lx, ly, lz


@njit(cache=True, inline="always")
def _field_ready(fld, bv, b, loc):
    """A field value of a block known to be filled (read only: no request bookkeeping in the loop)."""
    s = fld.slot[b]
    if s >= 0:
        return fld.data[np.int64(s) * bv + loc]
    return np.float32(0.0)


@njit(cache=True)
def neighbourhood_ready(occ, fld, use_field, cur, use_cur, sslot, alloc, stamp, tx, ty, tz):
    """Make sure every block of the 27-neighbourhood of tiled (tx, ty, tz) can be searched.

    Allocates missing search slots; returns 0 when ready, ``ST_NEED_SLOTS`` when no
    slot is free, ``ST_NEED_FIELD`` with the unfilled field block recorded in ``fld.need``,
    or ``ST_NEED_CURRENT`` with the unsampled current block recorded in ``cur.need``.
    Only voxels inside the grid count (the others are blocked and never opened).
    """
    nx, ny, nz = occ.shape
    bx_, by_, bz_ = occ.block
    bv = bx_ * by_ * bz_
    for ax in range(-1, 2, 2):
        x = min(max(tx + ax, 1), nx)
        for ay in range(-1, 2, 2):
            y = min(max(ty + ay, 1), ny)
            for az in range(-1, 2, 2):
                z = min(max(tz + az, 1), nz)
                b, _ = V.block_of(occ, x, y, z)
                if sslot[b] < 0 and not alloc_slot(sslot, alloc, stamp, bv, b):
                    return ST_NEED_SLOTS
                if use_field and (fld.slot[b] == V.FIELD_UNFILLED or fld.slot[b] == V.FIELD_REQUESTED):
                    fld.need[0] = 1
                    fld.need[1] = b
                    return ST_NEED_FIELD
                if use_cur and not request_block(cur, b):
                    return ST_NEED_CURRENT
    return 0


@njit(cache=True)
def astar_kernel(
    occ,  # world.validity.Occupancy: the block store's occupancy
    fld,  # world.validity.FieldView: the node cost field in the same blocks (unused by COST_DISTANCE)
    cur,  # currents.sampling.CurrentView: the current in the same blocks (read by COST_TRAVEL only)
    start,  # node id (block * BV + local index)
    goal_box,  # int64[6] tiled [lo_x, lo_y, lo_z, hi_x, hi_y, hi_z] (inclusive) of the goal set
    goal_mask,  # uint8[] C order over the goal box: 1 = goal voxel (a point goal: one voxel, [1])
    deltas,  # int64[m, 3] voxel steps
    lengths,  # float64[m] step lengths, metres
    boxmask,  # int64[m] bits of the 27-neighbourhood that must be free
    loff27,  # int64[27] in-block offsets of the 27-neighbourhood
    loffm,  # int64[m] in-block offset of each move
    oc,  # octile_constants(res)
    cost_mode,
    params,  # float64[:]
    heur_mode,
    heur_weight,
    sslot,  # int32[n_blocks] search slot of each block (-1: none)
    alloc,  # int64[2]: slots used, slots allocated
    g,
    stamp,
    parent,  # per-slot search state (float64, uint32, uint8)
    tnode,  # per-slot arrival time, s (float64; written by COST_TRAVEL only, else any array)
    gen,  # query generation (>= 1)
    heap,  # reusable heap storage, float64, interleaved: [2i] key (f - TIE*g), [2i + 1] node id (exact below 2^53)
    state,  # int64[N_STATE]: heap size, expansions so far, started flag (all 0 for a new query)
    max_expansions,
    chunk,  # at most this many expansions in this call
):
    """Run (a part of) one A* query.  Returns (status, goal_cost, heap).

    The goal is a set of voxels (a region; a point goal is the one-voxel set): the query
    ends when it pops a goal voxel, whose node id it records in ``state[S_GOAL]``.

    status: ``ST_FOUND`` (1), ``ST_NO_PATH`` (0, open list exhausted), ``ST_LIMIT``
    (-1, expansion limit reached), ``ST_MORE`` (2): ``chunk`` expansions done, call
    again with the same arguments (and the returned heap) to continue;
    ``ST_NEED_FIELD`` (3) / ``ST_NEED_SLOTS`` (4): the next node's neighbourhood
    needs a field block (recorded in ``fld.need``) or a search slot; fill or grow, then call
    again.  The query's whole state lives in the arguments -- g, stamp, parent, the
    heap and ``state`` -- so the caller can check for signals between calls and a
    query that is abandoned leaves nothing inconsistent (the next one takes a new
    generation).  Splitting a query into calls does not change its result.

    A node is expanded once (closed nodes are never reopened); duplicates left in
    the lazy heap by a cheaper re-push are skipped when popped, as their node is
    closed by then (the cheaper entry has the smaller key, h being a function of
    the node alone).  The start node's neighbourhood must be ready
    (:func:`neighbourhood_ready`) before the first call.
    """
    bx_, by_, bz_ = occ.block
    bv = np.int64(bx_ * by_ * bz_)
    res = occ.resolution
    open_s = np.uint32(2 * gen)
    closed_s = np.uint32(2 * gen + 1)
    n_moves = deltas.shape[0]
    use_cur = cost_mode == COST_TRAVEL
    use_field = cost_mode in (COST_RISK, COST_PAPER) or (use_cur and params[P_LAMBDA] > 0)
    gb = goal_box
    gny = gb[4] - gb[1] + 1
    gnz = gb[5] - gb[2] + 1
    all27 = (1 << 27) - 1
    _, nby, nbz = occ.nblocks
    multi = occ.slot.shape[0] > 1  # the dense layout is one block: no block arithmetic

    if state[S_STARTED] == 0:
        sx, sy, sz, sb, sl, _, _, _ = _tiled_coords(occ, start, bv)
        si = np.int64(sslot[sb]) * bv + sl
        g[si] = 0.0
        stamp[si] = open_s
        parent[si] = 255
        if use_cur:
            tnode[si] = 0.0
        e0 = V.field_at_block(fld, bv, sb, sl) if use_field else 0.0
        heap[0] = heur_weight * _heuristic(sx, sy, sz, gb, res, oc, heur_mode, cost_mode, params, e0)
        heap[1] = start
        state[S_SIZE] = 1
        state[S_EXPANDED] = 0
        state[S_STARTED] = 1
        state[S_GOAL] = -1
    size = state[S_SIZE]
    expanded = state[S_EXPANDED]
    stop_at = expanded + chunk
    lam = params[P_LAMBDA] if (cost_mode == COST_RISK or use_field) else 0.0
    n_lev = int(params[P_T_NLEV]) if use_cur else 0

    while size > 0:
        if expanded >= stop_at:
            state[S_SIZE] = size
            state[S_EXPANDED] = expanded
            return ST_MORE, 0.0, heap
        u = np.int64(heap[1])
        # the closed test first: a stale heap entry costs one division, not a coordinate decode
        ub = u // bv if multi else 0
        ul = u - ub * bv
        us = np.int64(sslot[ub]) * bv
        ui = us + ul
        closed = stamp[ui] == closed_s
        if not closed:
            lz = ul % bz_
            t = ul // bz_
            ly = t % by_
            lx = t // by_
            if multi:
                bz = ub % nbz
                t = ub // nbz
                ux = (t // nby) * bx_ + lx
                uy = (t % nby) * by_ + ly
                uz = bz * bz_ + lz
            else:
                ux, uy, uz = lx, ly, lz
            ob = occ.slot[ub]
            fast = (0 < lx < bx_ - 1 and 0 < ly < by_ - 1 and 0 < lz < bz_ - 1
                    and (ob >= 0 or ob == V.EMPTY))
            if not fast:
                st = neighbourhood_ready(occ, fld, use_field, cur, use_cur, sslot, alloc, stamp, ux, uy, uz)
                if st != 0:
                    state[S_SIZE] = size
                    state[S_EXPANDED] = expanded
                    return st, 0.0, heap
        size -= 1
        if size > 0:  # move the last entry to the root and sift it down (key and node side by side: one line)
            lk = heap[2 * size]
            ln = heap[2 * size + 1]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= size:
                    break
                if c + 1 < size and heap[2 * c + 2] < heap[2 * c]:
                    c += 1
                if heap[2 * c] < lk:
                    heap[2 * i] = heap[2 * c]
                    heap[2 * i + 1] = heap[2 * c + 1]
                    i = c
                else:
                    break
            heap[2 * i] = lk
            heap[2 * i + 1] = ln
        if closed:
            continue
        stamp[ui] = closed_s
        gu = g[ui]
        expanded += 1
        if (gb[0] <= ux <= gb[3] and gb[1] <= uy <= gb[4] and gb[2] <= uz <= gb[5]
                and goal_mask[((ux - gb[0]) * gny + (uy - gb[1])) * gnz + (uz - gb[2])] != 0):
            state[S_SIZE] = size
            state[S_EXPANDED] = expanded
            state[S_GOAL] = u
            return ST_FOUND, gu, heap
        if expanded >= max_expansions:
            state[S_SIZE] = size
            state[S_EXPANDED] = expanded
            return ST_LIMIT, gu, heap
        if fast:
            if ob == V.EMPTY:
                free = all27
            else:
                base = np.int64(ob) * bv + ul
                free = 0
                for b in range(27):
                    if occ.data[base + loff27[b]] == 0:
                        free |= 1 << b
        else:
            free = V.free_mask27(occ, ux, uy, uz)
        eu = _field_ready(fld, bv, ub, ul) if use_field else 0.0
        tu = 0.0
        cux = cuy = cuz = 0.0
        if use_cur:
            tu = tnode[ui]
            cux, cuy, cuz = current_at_block(cur, ub, ul, tu)
        for m in range(n_moves):
            bm = boxmask[m]
            if (free & bm) != bm:
                continue
            vx = ux + deltas[m, 0]
            vy = uy + deltas[m, 1]
            vz = uz + deltas[m, 2]
            if fast:
                vb = ub
                vl = ul + loffm[m]
                vi = us + vl
            else:
                vb, vl = V.block_of(occ, vx, vy, vz)
                vi = np.int64(sslot[vb]) * bv + vl
            sv = stamp[vi]
            if sv == closed_s:
                continue
            ev = _field_ready(fld, bv, vb, vl) if use_field else 0.0
            dt_step = 0.0
            if cost_mode == COST_DISTANCE:
                ng = gu + lengths[m]
            elif cost_mode == COST_RISK:
                ng = gu + lengths[m] * (1.0 + lam * 0.5 * (eu + ev))
            elif use_cur:
                cvx, cvy, cvz = current_at_block(cur, vb, vl, tu)
                step, dt_step = _travel(0.5 * (cux + cvx), 0.5 * (cuy + cvy), 0.5 * (cuz + cvz),
                                        deltas[m, 0] * res[0], deltas[m, 1] * res[1], deltas[m, 2] * res[2],
                                        lengths[m], params, n_lev)
                if dt_step < 0.0:
                    continue  # the current makes this edge impossible
                ng = gu + step * (1.0 + lam * 0.5 * (eu + ev))
            else:
                ng = gu + params[P_W_POT] * ev + params[P_W_DIST] * lengths[m]
            if sv != open_s or ng < g[vi]:
                g[vi] = ng
                stamp[vi] = open_s
                parent[vi] = m
                if use_cur:
                    tnode[vi] = tu + dt_step
                hv = heur_weight * _heuristic(vx, vy, vz, gb, res, oc, heur_mode, cost_mode, params, ev)
                kv = ng + hv - TIE * ng
                if 2 * size == heap.shape[0]:
                    heap = _grow(heap, 4 * size)
                i = size  # sift up
                size += 1
                v = vb * bv + vl
                while i > 0:
                    p = (i - 1) >> 1
                    if kv < heap[2 * p]:
                        heap[2 * i] = heap[2 * p]
                        heap[2 * i + 1] = heap[2 * p + 1]
                        i = p
                    else:
                        break
                heap[2 * i] = kv
                heap[2 * i + 1] = v
    state[S_SIZE] = 0
    state[S_EXPANDED] = expanded
    return ST_NO_PATH, np.inf, heap


@njit(cache=True)
def reconstruct(occ, sslot, parent, deltas, start, goal, max_len):
    """Tiled coordinates (rows) from start to goal, walking the parent moves back from goal."""
    bx_, by_, bz_ = occ.block
    bv = np.int64(bx_ * by_ * bz_)
    out = np.empty((max_len + 1, 3), dtype=np.int64)
    x, y, z, b, loc, _, _, _ = _tiled_coords(occ, goal, bv)
    n = 0
    v = goal
    while True:
        out[n, 0] = x
        out[n, 1] = y
        out[n, 2] = z
        n += 1
        if v == start or n > max_len:
            break
        m = parent[np.int64(sslot[b]) * bv + loc]
        x -= deltas[m, 0]
        y -= deltas[m, 1]
        z -= deltas[m, 2]
        b, loc = V.block_of(occ, x, y, z)
        v = b * bv + loc
    return out[:n][::-1].copy()
