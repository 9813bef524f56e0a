"""hybrid-ft-astar (issue #14): its pieces against independent oracles, its paths against the flyability check.

Oracles: numerical integration of the primitive ODE; brute-force minima of planar Dubins
lengths over goal headings; scipy's Dijkstra on the coarse graph; the closed-form geodesic
around a wall; the Vana-Owen shortest path in an empty world; ``path.verify.check_flyable``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ftastar.errors import InputError
from ftastar.path.dubins import dubins_length
from ftastar.path.dubins3d import dubins3d_shortest, max_curvature_3d
from ftastar.path.verify import check_flyable
from ftastar.pipeline import prepare, run
from ftastar.search import holonomic as H
from ftastar.search import hybrid_kernel as K
from ftastar.search.hybrid import Lattice
from ftastar.world.scenario import scenario_from_dict


def _scenario(obstacles=(), size=(120, 120, 40), start=(10, 60, 20), goal=(110, 60, 20), **extra):
    d = {"name": "hyb", "world": {"size": list(size), "resolution": 1.0, "obstacles": list(obstacles)},
         "start": list(start), "goal": list(goal)}
    d.update(extra)
    return prepare(scenario_from_dict(d))


def _flyable(setup, result):
    lim = result.stats
    chk = check_flyable(setup.world, result.samples, lim["turning_radius_m"], math.radians(lim["pitch_limit_deg"]))
    assert chk.ok, chk.message
    return chk


# ------------------------------------------------------------------ primitives
@pytest.mark.parametrize("omega,q,p0", [(0.08, 0.0, 0.0), (-0.05, 0.03, -0.1), (0.0, -0.04, 0.2), (0.07, 0.02, 0.15)])
def test_primitive_closed_form_matches_the_integrated_ode(omega, q, p0):
    h0, L = 0.7, 6.0

    def rhs(s, y):
        h, p = h0 + omega * s, p0 + q * s
        return [math.cos(p) * math.cos(h), math.cos(p) * math.sin(h), math.sin(p)]

    sol = solve_ivp(rhs, (0.0, L), [1.0, 2.0, 3.0], rtol=1e-11, atol=1e-12, dense_output=True)
    S = K.primitive_samples(1.0, 2.0, 3.0, h0, p0, omega, q, L, 12)
    ref = sol.sol(np.linspace(0.0, L, 13)).T
    np.testing.assert_allclose(S[:, :3], ref, atol=1e-8)
    np.testing.assert_allclose(S[:, 3], h0 + omega * np.linspace(0, L, 13))
    np.testing.assert_allclose(S[:, 4], p0 + q * np.linspace(0, L, 13))


def test_every_primitive_respects_the_curvature_and_pitch_limits():
    lat = Lattice(8.0, math.radians(20), 72, 2, 3.0, 0.05, (1.0, 1.0, 1.0))
    P = lat.primitives()
    assert P.shape == (5, 9, 4)
    for lev in range(5):
        for omega, q, nxt, valid in P[lev]:
            if not valid:
                assert nxt < 0 or nxt > 4
                continue
            p0 = (lev - 2) * lat.pitch_step_rad
            S = K.primitive_samples(0.0, 0.0, 0.0, 0.3, p0, omega, q, lat.primitive_length_m, 60)
            assert max_curvature_3d(S[:, :3]) <= (1 + 1e-6) / lat.turning_radius_m
            assert np.abs(S[:, 4]).max() <= lat.pitch_max_rad + 1e-12
            assert math.isclose(S[-1, 4], (nxt - 2) * lat.pitch_step_rad, abs_tol=1e-12)


# ------------------------------------------------------------------ the Dubins bound
def test_planar_point_bound_never_exceeds_the_best_goal_heading_and_is_tight_outside_the_circles():
    rng = np.random.default_rng(4)
    R = 7.0
    headings = np.linspace(0, 2 * math.pi, 1440, endpoint=False)
    tight = 0
    for _ in range(60):
        x, y, h = rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(-math.pi, math.pi)
        gx, gy = rng.uniform(-30, 30), rng.uniform(-30, 30)
        brute = min(dubins_length((x, y, h), (gx, gy, b), R) for b in headings)
        bound = K.planar_to_point_bound(x, y, h, gx, gy, R)
        assert bound <= brute + 1e-9
        c, s = math.cos(h), math.sin(h)
        u, v = c * (gx - x) + s * (gy - y), -s * (gx - x) + c * (gy - y)
        if math.hypot(u, v - R) > R and math.hypot(u, v + R) > R:
            assert bound >= brute - 0.05  # the heading grid's resolution
            tight += 1
    assert tight > 30


def test_dubins_bound_is_a_lower_bound_of_the_vana_owen_length():
    rng = np.random.default_rng(5)
    rho, pm = 8.0, math.radians(15)
    geo = np.zeros(K.N_GEO)
    geo[K.G_RH2] = rho * math.cos(pm) ** 2
    geo[K.G_SINPM] = math.sin(pm)
    for _ in range(25):
        q0 = (*rng.uniform(0, 60, 3), rng.uniform(-math.pi, math.pi))
        q1 = (*rng.uniform(0, 60, 3), rng.uniform(-math.pi, math.pi))
        geo[K.G_GX:K.G_GZ + 1] = q1[:3]
        geo[K.G_GHEAD] = q1[3]
        exact = dubins3d_shortest(q0, q1, rho, pm).length
        assert K.dubins_bound(*q0, geo) <= exact * (1 + 1e-9)
        geo[K.G_GHEAD] = math.nan  # free goal heading: a bound of every heading's length
        assert K.dubins_bound(*q0, geo) <= exact * (1 + 1e-9)


# ------------------------------------------------------------------ the obstacle-aware heuristic
def test_octile_overstatement_constant_is_the_maximum_ratio():
    t = np.linspace(0, 1, 801)[:, None]
    s = np.linspace(0, 1, 801)[None, :]
    r = (math.sqrt(3) * s + math.sqrt(2) * (t - s) + (1 - t)) / np.sqrt(1 + t * t + s * s)
    r[s > t] = 0
    assert r.max() <= H.OCTILE_OVERSTATEMENT < r.max() + 1e-4


def test_coarse_dijkstra_equals_scipy_on_a_weighted_grid():
    setup = _scenario([{"type": "box", "min": [40, 20, 0], "max": [50, 100, 40]},
                       {"type": "sphere", "center": [80, 60, 20], "radius": 10}], size=(120, 120, 40))
    rng = np.random.default_rng(1)
    goal = setup.problem.goal_m
    wcache = {}

    def weights(origin, cell, shape):
        w = 1.0 + rng.uniform(0, 3, shape)
        wcache["w"] = w
        return w, w

    h = H.holonomic_heuristic(setup.world, goal, None, cell_weights=weights, admissible=False, max_cells=20_000)
    free = H.coarse_free(setup.world.occupancy, np.int64(h.factor))
    w = np.where(free != 0, wcache["w"], np.inf)
    shp = free.shape
    idx = np.arange(free.size).reshape(shp)
    rows, cols, vals = [], [], []
    for d in [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1) if (a, b, c) != (0, 0, 0)]:
        sl_u = tuple(slice(max(0, -x), n - max(0, x)) for x, n in zip(d, shp, strict=True))
        sl_v = tuple(slice(max(0, x), n - max(0, -x)) for x, n in zip(d, shp, strict=True))
        length = math.sqrt(sum((x * c) ** 2 for x, c in zip(d, h.cell, strict=True)))
        cost = length * 0.5 * (w[sl_u] + w[sl_v])
        ok = np.isfinite(cost)
        rows.append(idx[sl_u][ok])
        cols.append(idx[sl_v][ok])
        vals.append(cost[ok])
    g = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(free.size,) * 2)
    src = tuple(np.clip(np.floor((goal - h.origin) / h.cell).astype(int), 0, np.array(shp) - 1))
    ref = dijkstra(g.tocsr(), indices=int(idx[src])).reshape(shp)
    both = np.isfinite(ref)
    assert both.sum() > 1000
    np.testing.assert_allclose(h.dist[both], ref[both], rtol=1e-12)
    assert np.all(np.isinf(h.dist[~both & (free != 0)]))


def _wrap_length(p, c, r, top, clockwise):
    """Tangent from p to the circle (c, r) plus the arc to the circle's point at angle ``top``."""
    v = np.asarray(p, float) - c
    d = float(np.linalg.norm(v))
    t = math.sqrt(d * d - r * r)
    best = math.inf
    for sgn in (1.0, -1.0):
        a = math.atan2(v[1], v[0]) + sgn * math.acos(r / d)
        arc = (a - top) % (2 * math.pi) if clockwise else (top - a) % (2 * math.pi)
        best = min(best, t + r * arc)
    return best


def test_admissible_holonomic_bound_is_below_the_geodesic_around_a_wall():
    # a full-height wall x in [55, 65], y in [0, 80]; inflated by r its plan view is a rectangle with
    # rounded top corners, and the geodesic from behind it wraps over them: tangent, arc, top, arc,
    # tangent (closed form); the vertical part unfolds, so the 3D geodesic is hypot(plan, dz)
    setup = _scenario([{"type": "box", "min": [55, 0, 0], "max": [65, 80, 40]}], start=(10, 30, 20),
                      goal=(110, 30, 20))
    goal = setup.problem.goal_m
    h = H.holonomic_heuristic(setup.world, goal, None, admissible=True)
    r = setup.world.inflation_m
    c1, c2 = np.array([55.0, 80.0]), np.array([65.0, 80.0])
    rng = np.random.default_rng(2)
    ratios = []
    for _ in range(200):
        p = np.array([rng.uniform(1, 50), rng.uniform(1, 75), rng.uniform(5, 35)])
        plan = (_wrap_length(p[:2], c1, r, math.pi / 2, clockwise=True) + 10.0
                + _wrap_length(goal[:2], c2, r, math.pi / 2, clockwise=False))
        geod = math.hypot(plan, goal[2] - p[2])
        assert h.at(p) <= geod + 1e-9
        ratios.append(h.at(p) / geod)
    # and it knows about the wall: well above the straight-line distance's share
    assert np.median(ratios) > 0.8


# ------------------------------------------------------------------ the planner
def test_empty_world_path_is_the_vana_owen_shortest_curve():
    setup = _scenario([], start=(10, 20, 10), goal=(100, 90, 25), start_heading_deg=0.0, goal_heading_deg=90.0)
    r, _ = run(setup, "hybrid-ft-astar", {"lam": 0.0})
    assert r.found, r.message
    lim = setup.limits
    exact = dubins3d_shortest((10, 20, 10, 0.0), (100, 90, 25, math.pi / 2), lim.turning_radius_m,
                              lim.max_pitch_rad).length
    assert r.length_m <= exact * (1 + 1e-3) + 1e-6
    assert r.length_m >= exact * (1 - 1e-3)
    _flyable(setup, r)


def test_goal_heading_is_honoured_and_the_path_is_flyable_around_obstacles():
    obs = [{"type": "sphere", "center": [60, 60, 20], "radius": 14},
           {"type": "box", "min": [30, 20, 0], "max": [40, 50, 40]},
           {"type": "cylinder", "center": [85, 75], "radius": 8, "z_min": 0, "z_max": 40}]
    setup = _scenario(obs, goal_heading_deg=-90.0)
    r, m = run(setup, "hybrid-ft-astar")
    assert r.found, r.message
    _flyable(setup, r)
    np.testing.assert_allclose(r.samples[0], setup.problem.start_m)
    np.testing.assert_allclose(r.samples[-1], setup.problem.goal_m)
    assert math.isclose(math.cos(r.headings_rad[-1] + math.pi / 2), 1.0, abs_tol=1e-6)
    # C1: the tangent turns by at most the curvature bound times the sample spacing
    T = np.diff(r.samples, axis=0)
    T /= np.linalg.norm(T, axis=1)[:, None]
    turn = np.arccos(np.clip(np.sum(T[1:] * T[:-1], axis=1), -1, 1))
    assert turn.max() <= 1.05 * 0.5 / r.stats["turning_radius_m"] + 1e-6
    assert m["min_clearance_m"] > 0


def test_same_problem_same_path():
    setup = _scenario([{"type": "sphere", "center": [60, 60, 20], "radius": 15}])
    a, _ = run(setup, "hybrid-ft-astar")
    setup.world.caches.clear()
    b, _ = run(setup, "hybrid-ft-astar")
    np.testing.assert_array_equal(a.samples, b.samples)
    assert a.expanded_nodes == b.expanded_nodes


def test_walled_in_goal_is_no_path_after_exhausting_the_lattice():
    # the goal sits in a closed room: no path, whatever the turning limits
    room = [{"type": "box", "min": [30, 0, 0], "max": [33, 36, 14]},
            {"type": "box", "min": [30, 0, 0], "max": [48, 3, 14]},
            {"type": "box", "min": [30, 33, 0], "max": [48, 36, 14]}]
    setup = _scenario(room, size=(48, 36, 14), start=(8, 18, 7), goal=(42, 18, 7))
    r, _ = run(setup, "hybrid-ft-astar", {"heading_bins": 16})
    assert r.status == "no_path"
    assert "even without turning limits" in r.message  # the obstacle-aware heuristic proves it at once
    # without that heuristic the search has to exhaust the lattice, at every speed profile
    r, _ = run(setup, "hybrid-ft-astar", {"heading_bins": 16, "pitch_levels": 0, "holonomic": "off"})
    assert r.status == "no_path"
    assert "no flyable path on the lattice" in r.message
    assert r.expanded_nodes > 1000
    assert [t["status"] for t in r.stats["profiles_tried"]] == ["no_path"] * 3


def test_budgets_are_reported_as_limits_not_no_path():
    obs = [{"type": "sphere", "center": [60, 60, 20], "radius": 14}]
    setup = _scenario(obs)
    r, _ = run(setup, "hybrid-ft-astar", {"max_expansions": 5, "slow_profiles": False})
    assert r.status == "limit" and "expansions budget" in r.message
    setup.world.caches.max_state_bytes = 1000
    r, _ = run(setup, "hybrid-ft-astar", {"slow_profiles": False})
    assert r.status == "limit" and "memory budget" in r.message


@pytest.mark.parametrize("params,field", [
    ({"heading_bins": 0}, "planner.heading_bins"),
    ({"primitive_length_m": 0.0}, "planner.primitive_length_m"),
    ({"primitive_length_m": 0.1}, "planner.primitive_length_m"),
    ({"heuristic_weight": 0.5}, "planner.heuristic_weight"),
    ({"steer_levels": 4}, "planner.steer_levels"),
])
def test_bad_parameters_name_the_field(params, field):
    setup = _scenario([])
    with pytest.raises(InputError) as e:
        run(setup, "hybrid-ft-astar", params)
    assert e.value.field == field


@pytest.mark.slow
def test_improved_ft_astar_is_rescued_by_the_kinodynamic_fallback_in_clutter():
    # generated 80-obstacle world (seed 500): neither grid path of the improved FT-A* can be smoothed
    from ftastar.experiments.generator import GeneratorParams, generate_scenario

    setup = prepare(generate_scenario(GeneratorParams(obstacles=80), 500))
    off, _ = run(setup, "improved-ft-astar", {"kinodynamic_fallback": False})
    assert off.status == "failed" and "smoothing failed" in off.message
    r, _ = run(setup, "improved-ft-astar")
    assert r.found and r.stats["search_used"] == "hybrid", r.message
    assert "smoothing failed" in r.stats["grid_smoothing_failure"]
    _flyable(setup, r)


def test_metrics_measure_the_curve_not_polyline_corners():
    setup = _scenario([{"type": "sphere", "center": [60, 60, 20], "radius": 15}])
    r, m = run(setup, "hybrid-ft-astar")
    assert r.found
    assert m["max_curvature"] is not None and m["max_curvature"] <= 1.02 / r.stats["turning_radius_m"]


def _shot_counting_search(fail_first: int, max_expansions: int):
    """An empty 80 m world, every state within the shot radius; shots fail ``fail_first`` times, then succeed."""
    from ftastar.search.hybrid import hybrid_search
    from ftastar.world.scenario import WorldSpec
    from ftastar.world.world import build_world

    world = build_world(WorldSpec(size=(80.0, 80.0, 20.0), resolution=1.0), 0.0, 0.0, False)
    lat = Lattice(8.0, math.radians(20), 72, 2, 3.0, 0.5, (1.0, 1.0, 1.0))
    goal = np.array([70.0, 40.0, 10.0])
    calls = []

    def shot(pose):
        calls.append(pose.copy())
        if len(calls) <= fail_first:
            return None
        S = np.linspace(pose[:3], goal, 50)
        return np.column_stack([S, np.zeros((50, 2))]), float(np.linalg.norm(goal - pose[:3]))

    out = hybrid_search(world.occupancy, lat, np.array([10.0, 40.0, 10.0]), np.array([math.pi]), goal, None, shot,
                        shot_every=50, shot_near=5, shot_radius_m=1e3, max_expansions=max_expansions)
    return out, calls


def test_failing_shots_back_off_near_the_goal():
    # every shot fails: without the back-off a shot would be tried every 5 expansions (about 600 in
    # 3,000); the interval grows by 5 every K.SHOT_BACKOFF_FAILS failures up to shot_every (50)
    out, calls = _shot_counting_search(10**9, 3000)
    assert out.status == "limit"
    n, spent = 0, 0
    while True:  # the schedule's count of shots in 3,000 expansions (each interval is a lower bound)
        spent += min(50, 5 * (1 + n // K.SHOT_BACKOFF_FAILS))
        if spent > 3000:
            break
        n += 1
    assert 0.5 * n <= len(calls) <= n + 1
    assert len(calls) < 3000 / 5 / 3
    # a shot that succeeds ends the search as before
    out, calls = _shot_counting_search(3, 3000)
    assert out.status == "found" and len(calls) == 4
