"""The obstacle-aware distance-to-goal of Hybrid A*: one backward Dijkstra on a coarse voxel grid.

Hybrid A* (Dolgov et al. 2008) takes the maximum of two heuristics; this is the
"holonomic with obstacles" one: the shortest 26-connected grid distance from
every cell to the goal, ignoring the vehicle's turning limits.

The grid is the world's occupancy coarsened by a power of two ``f`` (so a
coarse cell never straddles a 16^3 block edge the wrong way) until it has at
most ``max_cells`` cells; a coarse cell is passable when *any* of its voxels is
free (optimistic, so coarsening can only shorten distances).  The Dijkstra runs
from the goal's cell until it has settled every cell within ``stop_m`` (the
start's distance times a factor); a cell it did not settle gets the last
settled distance, a lower bound of its own.

As a lower bound of the length ``l`` of a continuous path from a point ``p`` to
the goal, :meth:`HolonomicHeuristic.at` (built ``admissible``) returns
``D[cell(p)] / OCTILE_OVERSTATEMENT - cell_diagonal``: the 26-connected metric
overstates the Euclidean one by at most ``OCTILE_OVERSTATEMENT`` (direction
about (1, 0.414, 0.318)), and the two cell offsets (``p`` and the goal from
their cells' centres) together are at most one cell diagonal.  In free space
this is a proven lower bound; around obstacles it rests, as in Hybrid A*, on
the grid path following the continuous geodesic's corridor (tested against the
closed-form geodesic around a wall, tests/test_hybrid.py).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..numba_cache import key_cache_on_sources
from ..world import validity as V

key_cache_on_sources(__file__, ("holonomic.py", "../world/validity.py"))

#: Largest ratio of the 26-connected grid distance to the Euclidean distance
#: (sqrt(3) c + sqrt(2) (b - c) + (a - b)) / |(a, b, c)|, maximised over a >= b >= c >= 0;
#: the exact maximum is 1.1280928 (rounded up here).
OCTILE_OVERSTATEMENT = 1.12810

#: Default size cap of the coarse grid (cells): 2^20 cells (4 m cells for a 400 m cube).
MAX_CELLS = 1 << 20


@njit(cache=True)
def coarse_free(occ, f):
    """uint8 grid of ``ceil(n / f)`` cells per axis: 1 where a cell holds at least one free voxel."""
    nx, ny, nz = occ.shape
    cx, cy, cz = (nx + f - 1) // f, (ny + f - 1) // f, (nz + f - 1) // f
    out = np.zeros((cx, cy, cz), dtype=np.uint8)
    bx_, by_, bz_ = occ.block
    nbx, nby, nbz = occ.nblocks
    bv = bx_ * by_ * bz_
    for bx in range(nbx):
        for by in range(nby):
            for bz in range(nbz):
                s = occ.slot[(bx * nby + by) * nbz + bz]
                if s == V.FULL:
                    continue
                # voxel range of the block inside the grid (tiled t = voxel + 1)
                i0, i1 = max(bx * bx_ - 1, 0), min((bx + 1) * bx_ - 1, nx)
                j0, j1 = max(by * by_ - 1, 0), min((by + 1) * by_ - 1, ny)
                k0, k1 = max(bz * bz_ - 1, 0), min((bz + 1) * bz_ - 1, nz)
                if i0 >= i1 or j0 >= j1 or k0 >= k1:
                    continue
                if s < 0:  # EMPTY or EMPTY_EDGE: every voxel inside the grid is free
                    for ci in range(i0 // f, (i1 - 1) // f + 1):
                        for cj in range(j0 // f, (j1 - 1) // f + 1):
                            for ck in range(k0 // f, (k1 - 1) // f + 1):
                                out[ci, cj, ck] = 1
                    continue
                base = np.int64(s) * bv
                for i in range(i0, i1):
                    for j in range(j0, j1):
                        row = base + ((i + 1 - bx * bx_) * by_ + (j + 1 - by * by_)) * bz_ - bz * bz_ + 1
                        for k in range(k0, k1):
                            if occ.data[row + k] == 0:
                                out[i // f, j // f, k // f] = 1
    return out


@njit(cache=True)
def _dijkstra(wpad, src, offs, steps, stop):
    """Costs from flat cell ``src`` of a padded weight grid, 26-connected, settled up to ``stop``.

    ``wpad`` (flat, C order, one cell of padding on every side) is each cell's cost per metre
    (>= 1; inf = blocked, and the padding is inf); a step between neighbours costs its length
    ``steps[n]`` (to neighbour offset ``offs[n]``) times the mean of the two weights.  Returns the
    cost per padded cell (inf where unreached) and the largest settled cost.

    Dial's bucket queue with buckets as wide as the cheapest step (Dinitz): every
    cost pushed from bucket ``b`` lands in a later bucket, so a bucket's cells are final
    when it is taken, whatever their order -- exact, without a heap's log factor.  The
    live costs span less than the dearest step, so the buckets form a ring.
    """
    n = wpad.shape[0]
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    width = steps.min()  # weights are >= 1
    wmax = 1.0
    for v in range(n):
        if wpad[v] != np.inf and wpad[v] > wmax:
            wmax = wpad[v]
    ring = int(steps.max() * wmax / width) + 2
    head = np.full(ring, -1, dtype=np.int64)
    cap = 1 << 16
    ent_node = np.empty(cap, dtype=np.int64)
    ent_next = np.empty(cap, dtype=np.int64)
    free_top = -1  # stack of consumed entries, linked through ent_next
    used = 0
    live = 0
    dist[src] = 0.0
    ent_node[0], ent_next[0] = src, -1
    head[0] = 0
    used = 1
    live = 1
    cur = 0
    last = 0.0
    stopped = False
    while live > 0:
        if cur * width > stop:
            stopped = True
            break
        slot = cur % ring
        e = head[slot]
        head[slot] = -1
        while e >= 0:
            u = ent_node[e]
            nxt = ent_next[e]
            ent_next[e] = free_top  # recycle the entry
            free_top = e
            e = nxt
            live -= 1
            if done[u]:
                continue  # stale: settled from an earlier bucket
            done[u] = True
            d = dist[u]
            if d > last:
                last = d
            wu = wpad[u]
            for m in range(offs.shape[0]):
                v = u + offs[m]
                wv = wpad[v]
                if done[v] or wv == np.inf:
                    continue
                nd = d + steps[m] * 0.5 * (wu + wv)
                if nd < dist[v]:
                    dist[v] = nd
                    if free_top >= 0:
                        f = free_top
                        free_top = ent_next[f]
                    else:
                        if used == cap:
                            cap *= 2
                            a2 = np.empty(cap, dtype=np.int64)
                            b2 = np.empty(cap, dtype=np.int64)
                            a2[:used] = ent_node[:used]
                            b2[:used] = ent_next[:used]
                            ent_node, ent_next = a2, b2
                        f = used
                        used += 1
                    bk = int(nd / width) % ring
                    ent_node[f] = v
                    ent_next[f] = head[bk]
                    head[bk] = f
                    live += 1
        cur += 1
    if stopped:  # an unsettled cell is at least as far as the last settled one
        for v in range(n):
            if not done[v] and wpad[v] != np.inf:
                dist[v] = max(last, min(dist[v], cur * width))
    return dist, last


@njit(cache=True, inline="always")
def holonomic_at(dist, origin, cell, corr, x, y, z):
    """The lower bound at point (x, y, z) m (see the module docstring); inf for an unreachable cell.

    ``corr`` (per cell) is what the point's and the goal's offsets from their cells' centres may cost.
    """
    i = int((x - origin[0]) / cell[0])
    j = int((y - origin[1]) / cell[1])
    k = int((z - origin[2]) / cell[2])
    i = min(max(i, 0), dist.shape[0] - 1)
    j = min(max(j, 0), dist.shape[1] - 1)
    k = min(max(k, 0), dist.shape[2] - 1)
    d = dist[i, j, k]
    if d == np.inf:
        return np.inf
    return max(0.0, d - corr[i, j, k])


@dataclass
class HolonomicHeuristic:
    """Distances to the goal on the coarse grid, and how to read them (numba-passable parts).

    Attributes
    ----------
    dist : ndarray, float64, (cx, cy, cz)
        Coarse-grid cost to the goal's cell, metres of cost (inf: cannot reach it), divided by
        ``OCTILE_OVERSTATEMENT`` when built ``admissible``.
    corr : ndarray, float64, (cx, cy, cz)
        Subtracted from a cell's bound: the most the two offsets from the cells' centres
        (the point's and the goal's, half a cell diagonal each) can cost.
    origin : ndarray (3,)
        The world's lower corner, metres.
    cell : ndarray (3,)
        Coarse cell edge lengths, metres (``factor`` voxels).
    factor : int
        Voxels per coarse cell edge.
    settled_m : float
        The largest settled distance (every farther cell reads this).
    build_s : float
        Time to build, seconds.
    """

    dist: np.ndarray
    corr: np.ndarray
    origin: np.ndarray
    cell: np.ndarray
    factor: int
    settled_m: float
    build_s: float

    def at(self, p_m) -> float:
        """The lower bound (metres) at one point."""
        p = np.asarray(p_m, dtype=np.float64)
        return float(holonomic_at(self.dist, self.origin, self.cell, self.corr, p[0], p[1], p[2]))


def coarsening_factor(shape, max_cells: int = MAX_CELLS) -> int:
    """The smallest power of two ``f`` whose coarse grid has at most ``max_cells`` cells."""
    f = 1
    while math.prod(-(-int(n) // f) for n in shape) > max_cells:
        f *= 2
    return f


def holonomic_heuristic(world, goal_m, start_m=None, *, cell_weights=None, admissible: bool = True,
                        stop_factor: float = 3.0, max_cells: int = MAX_CELLS) -> HolonomicHeuristic:
    """Build the obstacle-aware distance-to-goal of a world (one backward Dijkstra).

    Parameters
    ----------
    world : World
        Its inflated occupancy is read (block store or dense).
    goal_m : array-like (3,)
        The goal, metres.
    start_m : array-like (3,), optional
        With a start, the Dijkstra stops once it has settled every cell within
        ``stop_factor`` times the start's distance (the search rarely strays
        farther); without, it settles every reachable cell.
    cell_weights : callable, optional
        ``cell_weights(origin_m, cell_m, shape) -> (w_min, w_max)``: bounds of the cost per metre
        (>= 1) inside each coarse cell, e.g. ``1 + lam E`` from
        :func:`ftastar.fields.safety.cell_bounds`; without, every metre costs 1 (distance).
    admissible : bool
        True: the lower bound of the module docstring (grid cost / ``OCTILE_OVERSTATEMENT`` minus
        the cell offsets).  False: the grid cost-to-go of the point's cell itself, as Hybrid A*
        uses it (it may overstate the continuous cost by up to ``OCTILE_OVERSTATEMENT`` plus the
        offsets: the search is then bounded-suboptimal rather than admissible).
    stop_factor : float
        See ``start_m``.
    max_cells : int
        Size cap of the coarse grid.
    """
    t0 = time.perf_counter()
    occ = world.occupancy
    f = coarsening_factor(occ.shape, max_cells)
    free = coarse_free(occ, np.int64(f))
    cell = np.asarray(occ.resolution, dtype=np.float64) * f
    origin = np.asarray(occ.origin, dtype=np.float64)
    def cell_of(p):
        c = np.floor((np.asarray(p, dtype=np.float64) - origin) / cell).astype(np.int64)
        return np.clip(c, 0, np.array(free.shape) - 1)

    src = cell_of(goal_m)
    free[tuple(src)] = 1
    if cell_weights is None:
        wmin = wmax = np.ones(free.shape)
    else:
        wmin, wmax = (np.asarray(w, dtype=np.float64) for w in cell_weights(origin, cell, free.shape))
    wpad = np.full(tuple(n + 2 for n in free.shape), np.inf)
    wpad[1:-1, 1:-1, 1:-1] = np.where(free != 0, wmin, np.inf)
    half = 0.5 * float(np.linalg.norm(cell))
    corr = half * (wmax + wmax[tuple(src)])
    stop = np.inf
    if start_m is not None:
        # bound by the straight line, generously (obstacles and the field lengthen the start's cost)
        stop = stop_factor * float(np.abs((cell_of(start_m) - src) * cell).sum()) + float(np.linalg.norm(cell))
        stop *= float(wmax.max())
    py, pz = wpad.shape[1], wpad.shape[2]
    d = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1) if (a, b, c) != (0, 0, 0)]
    offs = np.array([(a * py + b) * pz + c for a, b, c in d], dtype=np.int64)
    steps = np.array([math.sqrt((a * cell[0]) ** 2 + (b * cell[1]) ** 2 + (c * cell[2]) ** 2) for a, b, c in d])
    s0 = ((src[0] + 1) * py + src[1] + 1) * pz + src[2] + 1
    flat, last = _dijkstra(wpad.reshape(-1), np.int64(s0), offs, steps, float(stop))
    dist = np.ascontiguousarray(flat.reshape(wpad.shape)[1:-1, 1:-1, 1:-1])
    if admissible:
        dist /= OCTILE_OVERSTATEMENT
    else:
        corr = np.zeros_like(corr)
    return HolonomicHeuristic(dist, corr, origin, cell, f, float(last), time.perf_counter() - t0)
