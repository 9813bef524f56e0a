"""Dubins smoothing of a pruned waypoint path, paper §3.3.2 (eq. 28-35), in 3D.

Each pair of consecutive waypoints is joined by the shortest 3D Dubins path
(horizontal turning radius and pitch limit of the vehicle, :mod:`.dubins3d`);
the heading at an interior waypoint bisects the horizontal directions of its two
segments, the start and goal headings follow the first and last segment unless
they are given (a fixed start heading: the vehicle's, when it replans).  The
paper stays in the plane (eq. 28-35 are the 2D tangent construction); its world
is 3D, so we climb with the Dubins-airplane decomposition.

Every piece is re-checked against the inflated grid by exact traversal of its
samples (spacing ``step_m``; the chord of an arc of radius ``rho`` strays at most
``step^2 / (8 rho)`` from it, far below the conservative inflation margin).  A
colliding piece is refined by re-inserting the middle node of the raw path it
replaced, and the pass repeats, until the whole path is free; if a piece cannot
be refined any further the smoothing fails and says where -- it never returns a
colliding path or one that breaks the curvature or pitch limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .dubins3d import dubins3d_shortest, max_curvature_and_pitch
from .polyline import segment_headings


@dataclass
class SmoothResult:
    ok: bool
    samples: np.ndarray  # (M, 5): x, y, z (m), heading, pitch (rad)
    waypoints: np.ndarray  # control points actually used (m)
    refinements: int = 0
    message: str = ""
    max_curvature: float = 0.0  # 1/m (horizontal)
    max_pitch_rad: float = 0.0
    piece_cases: dict = field(default_factory=dict)


def waypoint_headings(W: np.ndarray) -> np.ndarray:
    """Heading (rad) at each waypoint: bisector of the adjacent horizontal directions."""
    if len(W) < 2:
        return np.zeros(len(W))
    # vertical-only segments take the heading of the nearest segment that has one
    seg = segment_headings(W, 1e-9, fill="nearest")
    h = np.empty(len(W))
    h[0], h[-1] = seg[0], seg[-1]
    a, b = seg[:-1], seg[1:]
    h[1:-1] = np.arctan2(np.sin(a) + np.sin(b), np.cos(a) + np.cos(b))
    return h


def relax_climbs(world, W: np.ndarray, pitch_max_rad: float, slack: float = 0.95) -> np.ndarray:
    """Move interior waypoints vertically so that no straight piece climbs steeper than the limit.

    A grid path climbs in 45-degree steps wherever it likes; a pitch-limited
    vehicle would need helical turns there.  If the whole path can be flown within
    ``slack * pitch_max`` on straight pieces, this finds the heights closest to the
    original inside the feasible band (forward/backward propagation of
    ``|dz_i| <= tan(pitch) * L_i`` from both ends, L_i the horizontal piece
    length) and keeps them if the re-heighted polyline is still collision-free.
    Otherwise the waypoints are returned unchanged (the Dubins pieces then climb
    with helices).
    """
    W = np.asarray(W, dtype=np.float64)
    if len(W) < 3:
        return W
    L = np.hypot(*np.diff(W[:, :2], axis=0).T)
    g = math.tan(slack * pitch_max_rad)
    reach = np.concatenate([[0.0], np.cumsum(L)])  # horizontal arc length to each waypoint
    z0, z1, total = W[0, 2], W[-1, 2], reach[-1]
    if abs(z1 - z0) > g * total:
        return W  # the overall climb is too steep for straight pieces
    lo = np.maximum(z0 - g * reach, z1 - g * (total - reach))
    hi = np.minimum(z0 + g * reach, z1 + g * (total - reach))
    z = np.clip(W[:, 2], lo, hi)
    # inside the band, one forward and one backward pass enforce every piece's slope
    for i in range(1, len(z)):
        z[i] = min(max(z[i], z[i - 1] - g * L[i - 1]), z[i - 1] + g * L[i - 1])
    for i in range(len(z) - 2, -1, -1):
        z[i] = min(max(z[i], z[i + 1] - g * L[i]), z[i + 1] + g * L[i])
    if np.any(np.abs(np.diff(z)) > g * L * (1 + 1e-9) + 1e-9) or np.allclose(z, W[:, 2]):
        return W
    out = W.copy()
    out[:, 2] = z
    return out if world.polyline_free(out) else W


def dubins_smooth(world, waypoints_m, raw_m, raw_index, rho_m: float, pitch_max_rad: float,
                  step_m: float = 0.5, max_refinements: int = 400, model: str = "vana_owen",
                  max_radius_factor: float = 4.0, start_heading_rad: float | None = None,
                  goal_heading_rad: float | None = None) -> SmoothResult:
    """Join pruned waypoints with 3D Dubins pieces; refine until collision-free.

    Parameters
    ----------
    world : World
        Collision model (inflated occupancy).
    waypoints_m : (m, 3)
        Pruned waypoints; ``raw_m[raw_index[i]] == waypoints_m[i]``.
    raw_m : (n, 3)
        The grid path before pruning (refinement re-inserts its nodes).
    rho_m, pitch_max_rad : float
        Minimum turning radius (m) and maximum |pitch| (rad) of the vehicle.
    max_radius_factor : float
        Bound of a climbing piece's horizontal radius, in units of ``rho``
        (keeps climbs as compact helices rather than huge circles).
    start_heading_rad, goal_heading_rad : float, optional
        Fixed headings (rad, from +x counter-clockwise) of the first and last pose: the
        path leaves the start tangent to ``start_heading_rad`` (a vehicle replanning from
        where it is and where it points) and arrives along ``goal_heading_rad``; None: the
        first / last segment's direction.
    """
    W0 = np.atleast_2d(np.asarray(waypoints_m, dtype=np.float64))
    if len(W0) == 0:
        raise ValueError("dubins_smooth needs at least one waypoint")
    if len(W0) == 1 or np.all(np.abs(W0 - W0[0]) <= 1e-12):
        # start == goal: a zero-length path is a normal result, one sample at the point, level, heading 0
        one = np.concatenate([W0[0], [0.0, 0.0]])[None, :]
        return SmoothResult(True, one, W0[:1].copy(), 0, "", 0.0, 0.0, {})
    W = [np.asarray(p, float) for p in relax_climbs(world, waypoints_m, pitch_max_rad)]
    idx = [int(i) for i in raw_index]
    raw = np.asarray(raw_m, float)
    cache: dict = {}
    refinements = 0

    def piece(p0, h0, p1, h1):
        key = (tuple(np.round(p0, 9)), round(h0, 12), tuple(np.round(p1, 9)), round(h1, 12))
        if key not in cache:
            path = dubins3d_shortest((*p0, h0), (*p1, h1), rho_m, pitch_max_rad, model=model,
                                     max_horizontal_radius=max_radius_factor * rho_m)
            S = path.sample(step_m)
            cache[key] = (path, S, world.polyline_free(S[:, :3]))
        return cache[key]

    while True:
        Wa = np.asarray(W)
        H = waypoint_headings(Wa)
        if start_heading_rad is not None:
            H[0] = float(start_heading_rad)
        if goal_heading_rad is not None:
            H[-1] = float(goal_heading_rad)
        bad = None
        pieces = []
        for i in range(len(W) - 1):
            path, S, free = piece(Wa[i], float(H[i]), Wa[i + 1], float(H[i + 1]))
            if not free:
                bad = i
                break
            pieces.append((path, S))
        if bad is None:
            break
        lo, hi = idx[bad], idx[bad + 1]
        if hi - lo < 2 or refinements >= max_refinements:
            where = np.round(Wa[bad], 1).tolist()
            return SmoothResult(False, np.empty((0, 5)), Wa, refinements,
                                f"no collision-free Dubins piece (turning radius {rho_m:.1f} m, pitch limit "
                                f"{math.degrees(pitch_max_rad):.1f} deg) near {where} after {refinements} refinements")
        mid = (lo + hi) // 2
        W.insert(bad + 1, raw[mid])
        idx.insert(bad + 1, mid)
        refinements += 1

    samples = np.vstack([S if k == 0 else S[1:] for k, (_, S) in enumerate(pieces)])
    kmax, pmax = max_curvature_and_pitch(samples)
    cases: dict = {}
    for path, _ in pieces:
        cases[path.case] = cases.get(path.case, 0) + 1
    return SmoothResult(True, samples, np.asarray(W), refinements, "", float(kmax), float(pmax), cases)
