"""Any-angle post-processing that keeps a travel objective (time or energy in a current).

A grid path bends where the optimum is straight or smoothly curved; two steps remove
that bias without ever making the objective worse:

1. **String pulling** (:func:`pull_taut`): from each kept vertex the farthest later vertex
   whose straight segment is free (exact traversal) and no more costly (time or energy in
   the current, :func:`ftastar.currents.travel.path_travel`) than the stretch it replaces --
   and, with a field, no more exposed (eq. 27's potential profile) -- replaces the stretch.
2. **Vertex relaxation** (:func:`relax_vertices`): the pulled polyline, subdivided, has its
   interior vertices moved by bounded L-BFGS to minimise the objective; the result is kept
   only if every segment is free and the objective fell (otherwise the longest step back
   towards the pulled polyline that is free and not worse).
"""

from __future__ import annotations

import numpy as np

from ..currents.base import CurrentField
from ..currents.travel import SpeedPlan, path_travel, segment_costs
from ..fields.safety import with_field_blocks
from ..world import validity as V

#: Later vertices tried past the last accepted one before the pull from an anchor stops.
LOOKAHEAD = 48


def _cost(points, current, plan, t0_s, step_m) -> float:
    est = path_travel(points, current, plan, t0_s, step_m)
    return est.cost(plan.objective) if est.feasible else np.inf


def pull_taut(world, points_m, current: CurrentField | None, plan: SpeedPlan, field=None,
              step_m: float = 1.0) -> np.ndarray:
    """Indices of the vertices kept by objective-aware string pulling (see the module doc).

    Parameters
    ----------
    world : World
        Its occupancy decides free segments.
    points_m : (n, 3) ndarray
        The path, metres.
    current, plan
        The current and the speed plan whose objective must not rise.
    field : SafetyField, optional
        With a field a shortcut must also not raise the maximum potential along the stretch.
    step_m : float
        Piece length of the travel evaluation, metres.
    """
    P = np.ascontiguousarray(points_m, dtype=float)
    n = len(P)
    if n <= 2:
        return np.arange(n)
    occ = world.occupancy
    est = path_travel(P, current, plan, 0.0, step_m)
    seg_cost = est.segment_cost if est.segment_cost is not None else np.zeros(n - 1)
    cum = np.concatenate([[0.0], np.cumsum(seg_cost)])
    cum_t = np.concatenate([[0.0], np.cumsum(est.segment_time_s if est.segment_time_s is not None
                                             else np.zeros(n - 1))])
    seg_max = None
    if field is not None:
        seg_max = with_field_blocks(field, lambda view: np.array(
            [V.segment_max(view, occ, P[k], P[k + 1]) for k in range(n - 1)]))
    keep = [0]
    i = 0
    while i < n - 1:
        best = i + 1
        misses = 0
        for j in range(i + 2, n):
            ok = bool(V.segment_free(occ, P[i], P[j]))
            if ok:
                c = _cost(P[[i, j]], current, plan, cum_t[i], step_m)
                ok = c <= cum[j] - cum[i] + 1e-9 * max(1.0, cum[j] - cum[i])
            if ok and seg_max is not None:
                pj = with_field_blocks(field, lambda view, a=P[i], b=P[j]: V.segment_max(view, occ, a, b))
                ok = pj <= seg_max[i:j].max() + 1e-12
            if ok:
                best = j
                misses = 0
            else:
                misses += 1
                if misses >= LOOKAHEAD:
                    break
        keep.append(best)
        i = best
    return np.asarray(keep, dtype=np.int64)


def _subdivide(P: np.ndarray, n_segments: int) -> np.ndarray:
    L = np.linalg.norm(np.diff(P, axis=0), axis=1)
    per = np.maximum(1, np.round(n_segments * L / max(L.sum(), 1e-12)).astype(int))
    out = [P[0]]
    for k in range(len(L)):
        for s in range(1, per[k] + 1):
            out.append(P[k] + (P[k + 1] - P[k]) * s / per[k])
    return np.asarray(out)


def relax_vertices(world, points_m, current: CurrentField | None, plan: SpeedPlan, n_segments: int = 24,
                   max_iter: int = 200) -> tuple[np.ndarray, dict]:
    """Move the interior vertices of a polyline to lower its travel objective (see the module doc).

    The objective is the sum of :func:`~ftastar.currents.travel.segment_costs` (each segment
    at its start time on the input path); its gradient is taken by central differences,
    all perturbations in one vectorised call (a vertex moves only its two segments).
    Returns the new polyline (never worse than the input by :func:`path_travel`, every
    segment free) and stats (``relax_cost_before``, ``relax_cost_after`` in the objective's
    units, ``relax_iterations``).
    """
    P0 = _subdivide(np.asarray(points_m, float), n_segments)
    total = float(np.linalg.norm(np.diff(P0, axis=0), axis=1).sum())
    step = max(total / 400.0, 1e-3)
    before = _cost(P0, current, plan, 0.0, step)
    stats = {"relax_cost_before": before, "relax_cost_after": before, "relax_iterations": 0}
    m = len(P0) - 2
    if m <= 0 or not np.isfinite(before):
        return np.asarray(points_m, float), stats
    est = path_travel(P0, current, plan, 0.0, step)
    assert est.segment_time_s is not None  # a feasible estimate has its segments
    t_seg = np.concatenate([[0.0], np.cumsum(est.segment_time_s)[:-1]])  # start time of each segment
    grid = world.grid
    half = 0.5 * np.asarray(grid.resolution, float)
    lo = np.asarray(grid.origin, float) + half
    hi = np.asarray(grid.upper_m, float) - half
    inner = P0[1:-1]
    big = 10.0 * before
    h = 1e-4 * max(total, 1.0) / len(P0)
    eye = np.eye(3)

    def cost_and_grad(x):
        X = np.vstack([P0[:1], x.reshape(-1, 3), P0[-1:]])
        seg = segment_costs(X[:-1], X[1:], current, plan, t_seg)
        f = float(seg.sum())
        if not np.isfinite(f):
            return big, np.zeros_like(x)
        # vertex k (1..m) moved by +-h along each axis: its segments k-1 (X[k-1] -> X[k]) and k (X[k] -> X[k+1])
        k = np.repeat(np.arange(1, m + 1), 3)
        dv = np.tile(eye, (m, 1)) * h
        Xk = X[k]
        A = np.concatenate([X[k - 1], X[k - 1], Xk + dv, Xk - dv])
        B = np.concatenate([Xk + dv, Xk - dv, X[k + 1], X[k + 1]])
        ts = np.concatenate([t_seg[k - 1], t_seg[k - 1], t_seg[k], t_seg[k]])
        c = segment_costs(A, B, current, plan, ts).reshape(4, -1)
        grad = ((c[0] + c[2]) - (c[1] + c[3])) / (2 * h)
        if not np.all(np.isfinite(grad)):
            grad = np.nan_to_num(grad, nan=0.0, posinf=0.0, neginf=0.0)
        return f, grad

    bounds = [(lo[d], hi[d]) for _ in range(m) for d in range(3)]
    from scipy.optimize import minimize  # here: scipy.optimize costs ~0.15 s to import, most plans never relax

    res = minimize(cost_and_grad, inner.ravel(), jac=True, method="L-BFGS-B", bounds=bounds,
                   options={"maxiter": max_iter})
    stats["relax_iterations"] = int(res.nit)
    target = res.x.reshape(-1, 3)
    occ = world.occupancy
    for a in (1.0, 0.5, 0.25, 0.125):
        Q = np.vstack([P0[:1], inner + a * (target - inner), P0[-1:]])
        if not np.all(V.segments_free(occ, np.ascontiguousarray(Q[:-1]), np.ascontiguousarray(Q[1:]))):
            continue
        c = _cost(Q, current, plan, 0.0, step)
        if c < before:
            stats["relax_cost_after"] = c
            return Q, stats
    return np.asarray(points_m, float), stats
