"""The paper's §4 baselines: RRT, RRT*, ACO, EACO and the OMPL bridge, on small worlds."""

import itertools

import numpy as np
import pytest

from ftastar.planners import PlanningProblem, make_planner
from ftastar.world.obstacles import signed_distance_points
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.world import build_world

RADIUS, MARGIN = 0.5, 1.0

SMALL = {
    "name": "small-baselines",
    "world": {
        "size": [60, 60, 60],
        "resolution": 1.0,
        "obstacles": [
            {"type": "sphere", "center": [20, 22, 20], "radius": 8},
            {"type": "box", "min": [30, 10, 25], "max": [40, 45, 40]},
            {"type": "sphere", "center": [42, 40, 38], "radius": 7},
            {"type": "box", "min": [10, 35, 5], "max": [25, 45, 30]},
            {"type": "cylinder", "center": [28, 30], "radius": 4, "z_min": 0, "z_max": 60},
        ],
    },
    "start": [5, 5, 5],
    "goal": [55, 55, 55],
}

WALL = {
    "name": "wall",
    "world": {
        "size": [40, 40, 40],
        "resolution": 1.0,
        "obstacles": [{"type": "box", "min": [-1, -1, 18], "max": [41, 41, 22]}],
    },
    "start": [5, 5, 5],
    "goal": [35, 35, 35],
}

# small budgets that still solve the small world reliably
FAST = {
    "rrt": dict(max_iterations=5000, max_time_s=None),
    "rrt-star": dict(max_iterations=4000, max_time_s=None),
    "aco": dict(n_ants=10, max_iterations=15, max_time_s=None),
    "eaco": dict(n_ants=10, max_iterations=15, max_time_s=None),
}


def _world(spec):
    sc = scenario_from_dict(spec)
    return build_world(sc.world, vehicle_radius_m=RADIUS, safety_margin_m=MARGIN), sc


@pytest.fixture(scope="module")
def small():
    return _world(SMALL)


def problem(world_sc, seed=0):
    w, sc = world_sc
    return PlanningProblem(w, sc.start, sc.goal, seed=seed)


def assert_collision_free(world, res, start, goal):
    wp = res.waypoints
    assert np.allclose(wp[0], start) and np.allclose(wp[-1], goal)
    assert world.polyline_free(wp)
    # independent check: dense samples against the analytic (un-inflated) obstacles
    seg = np.diff(wp, axis=0)
    n = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) / 0.05).astype(int), 1)
    pts = np.vstack([wp[i] + np.linspace(0, 1, n[i] + 1)[:, None] * seg[i] for i in range(len(seg))])
    d = signed_distance_points(world.obstacles, pts)
    assert d.min() >= 0.0
    # conservative inflation promises the full vehicle envelope
    assert d.min() >= RADIUS + MARGIN - 1e-6
    lo, hi = world.grid.origin, world.grid.upper_m
    assert np.all(pts >= lo) and np.all(pts <= hi)


@pytest.mark.parametrize("name", list(FAST))
def test_planner_finds_collision_free_path(small, name):
    pb = problem(small, seed=1)
    res = make_planner(name, **FAST[name]).plan(pb)
    assert res.status == "found", res.message
    assert_collision_free(small[0], res, pb.start_m, pb.goal_m)
    straight = float(np.linalg.norm(pb.goal_m - pb.start_m))
    assert straight <= res.length_m < 2.0 * straight
    assert res.expanded_nodes > 0 and res.search_time_s >= 0 and res.total_time_s >= res.search_time_s
    assert res.stats["iterations"] >= 1


@pytest.mark.parametrize("name", list(FAST))
def test_same_seed_same_result(small, name):
    a = make_planner(name, **FAST[name]).plan(problem(small, seed=7))
    b = make_planner(name, **FAST[name]).plan(problem(small, seed=7))
    assert a.status == b.status == "found"
    assert np.array_equal(a.waypoints, b.waypoints)
    assert a.expanded_nodes == b.expanded_nodes
    # the planner's own seed overrides the problem's
    c = make_planner(name, seed=7, **FAST[name]).plan(problem(small, seed=99))
    assert np.array_equal(a.waypoints, c.waypoints)
    d = make_planner(name, **FAST[name]).plan(problem(small, seed=8))
    assert not np.array_equal(a.waypoints, d.waypoints)


def test_rrt_star_not_longer_than_rrt(small):
    rrt, star = [], []
    for s in range(5):
        rrt.append(make_planner("rrt", max_iterations=4000, max_time_s=None).plan(problem(small, s)).length_m)
        star.append(make_planner("rrt-star", max_iterations=4000, max_time_s=None).plan(problem(small, s)).length_m)
    rrt, star = np.array(rrt), np.array(star)
    assert np.median(star) <= np.median(rrt)
    # with the same seed the two trees share their vertices, so RRT* is never worse
    assert np.all(star <= rrt + 1e-9)


def test_rrt_star_improves_until_budget(small):
    res = make_planner("rrt-star", max_iterations=6000, max_time_s=None).plan(problem(small, 3))
    st = res.stats
    assert st["iterations"] == 6000 and st["first_solution_iteration"] is not None
    assert st["first_solution_time_s"] is not None
    costs = [h["cost_m"] for h in st["best_cost_history"]]
    assert len(costs) >= 2 and all(a >= b for a, b in itertools.pairwise(costs))
    assert costs[-1] == pytest.approx(res.length_m, abs=1e-3)
    assert st["cost_m"] == pytest.approx(res.length_m, rel=1e-9)
    assert res.expanded_nodes <= 6001


def test_rrt_time_budget(small):
    """RRT* spends its whole time budget (no iteration budget); how soon it stops after is for benchmarks."""
    res = make_planner("rrt-star", max_iterations=None, max_time_s=0.2).plan(problem(small, 0))
    assert res.found and res.search_time_s >= 0.2 and res.stats["iterations"] > 0


def test_eaco_not_longer_than_aco(small):
    aco, eaco = [], []
    for s in range(3):
        aco.append(make_planner("aco", **FAST["aco"]).plan(problem(small, s)).length_m)
        eaco.append(make_planner("eaco", **FAST["eaco"]).plan(problem(small, s)).length_m)
    assert np.median(eaco) <= np.median(aco)


def test_aco_stats(small):
    res = make_planner("eaco", **FAST["eaco"]).plan(problem(small, 0))
    st = res.stats
    assert st["iterations"] == 15 and st["ants_walked"] == 150
    assert 0 < st["success_rate"] <= 1 and 0 <= st["success_rate_last_iteration"] <= 1
    assert st["raw_ant_path_length_m"] >= res.length_m - 1e-9  # pruning only shortens
    # node count = distinct voxels visited, at least the voxels of one ant path
    assert res.expanded_nodes == st["pheromone_table_entries"] >= 50


@pytest.mark.parametrize("name", list(FAST))
def test_unreachable_goal(name):
    ws = _world(WALL)
    pb = problem(ws, 0)
    budget = dict(FAST[name])
    if name in ("aco", "eaco"):
        budget.update(max_iterations=3)
    res = make_planner(name, **budget).plan(pb)
    assert res.status != "found"
    assert res.status == "limit" and "budget" in res.message
    assert len(res.waypoints) == 0 and np.isnan(res.length_m)


def test_blocked_start_fails(small):
    w, sc = small
    pb = PlanningProblem(w, (20, 22, 20), sc.goal)  # inside the sphere
    for name in FAST:
        res = make_planner(name, **FAST[name]).plan(pb)
        assert res.status == "failed" and "start" in res.message


@pytest.mark.parametrize(
    "name,params,field",
    [
        ("rrt", dict(step_m=-1.0), "step_m"),
        ("rrt", dict(goal_bias=1.0), "goal_bias"),
        ("rrt", dict(max_iterations=0), "max_iterations"),
        ("rrt", dict(max_iterations=None, max_time_s=None), "max_iterations"),
        ("rrt-star", dict(rewire_factor=0.5), "rewire_factor"),
        ("rrt-star", dict(max_time_s=-2), "max_time_s"),
        ("rrt-star", dict(seed=-1), "seed"),
        ("aco", dict(n_ants=0), "n_ants"),
        ("aco", dict(rho=0.0), "rho"),
        ("aco", dict(heuristic="manhattan"), "heuristic"),
        ("aco", dict(max_steps=2.5), "max_steps"),
        ("eaco", dict(q0=1.0), "q0"),
        ("eaco", dict(p_best=0.0), "p_best"),
        ("eaco", dict(backtrack="yes"), "backtrack"),
        ("aco", dict(beta="big"), "beta"),
    ],
)
def test_bad_parameters(name, params, field):
    with pytest.raises(ValueError, match=field):
        make_planner(name, **params)


def test_bad_parameters_direct_classes():
    from ftastar.planners.aco import ACOPlanner, EACOPlanner
    from ftastar.planners.rrt import RRTPlanner, RRTStarPlanner

    with pytest.raises(ValueError, match=r"planner\.step_m: must be a finite number > 0"):
        RRTPlanner(step_m=0)
    with pytest.raises(ValueError, match="radius_cap_factor"):
        RRTStarPlanner(radius_cap_factor=0)
    with pytest.raises(ValueError, match="alpha"):
        ACOPlanner(alpha=-1)
    with pytest.raises(ValueError, match="global_best_period"):
        EACOPlanner(global_best_period=0)


def test_neighbour_grid_matches_brute_force():
    from ftastar.planners.rrt import _d2, _near, _nearest, _rebuild_buckets

    rng = np.random.default_rng(0)
    lo = np.zeros(3)
    for n, h in ((50, 10.0), (3000, 7.0), (3000, 40.0)):
        nodes = rng.random((n, 3)) * np.array([100.0, 60.0, 80.0])
        dims = np.ceil(np.array([100.0, 60.0, 80.0]) / h).astype(np.int64)
        head = np.empty(int(np.prod(dims)), np.int64)
        nxt = np.empty(n, np.int64)
        _rebuild_buckets(nodes, n, head, nxt, lo, h, dims)
        out = np.empty(n, np.int64)
        for q in rng.random((100, 3)) * np.array([100.0, 60.0, 80.0]):
            d = np.linalg.norm(nodes - q, axis=1)
            i = _nearest(nodes, n, q, head, nxt, lo, h, dims)
            assert d[i] == pytest.approx(d.min())
            r = 9.0
            m = _near(nodes, n, q, r, head, nxt, lo, h, dims, out)
            assert set(out[:m].tolist()) == set(np.nonzero(d <= r)[0].tolist())
    assert _d2 is not None


# ------------------------------------------------------------------ OMPL bridge
def _ompl():
    try:
        from ompl import base  # noqa: F401
    except Exception as err:  # pragma: no cover
        pytest.skip(f"the optional 'ompl' package cannot be imported ({err}); OMPL bridge tests skipped")


def test_ompl_bridge_finds_path(small):
    _ompl()
    pb = problem(small, 0)
    for name in ("RRTstar", "RRTConnect"):
        res = make_planner(f"ompl:{name}", max_time_s=0.5).plan(pb)
        assert res.planner == f"ompl:{name}"
        assert res.status == "found", res.message
        assert_collision_free(small[0], res, pb.start_m, pb.goal_m)
        assert res.expanded_nodes > 0


def test_ompl_bridge_parameters():
    _ompl()
    from ftastar.planners.ompl_bridge import OMPLPlanner

    with pytest.raises(ValueError, match=r"valid: .*RRTstar"):
        OMPLPlanner("NoSuchPlanner")
    with pytest.raises(ValueError, match=r"planner\.warp_speed: unknown parameter.*goal_bias"):
        OMPLPlanner("RRTstar", warp_speed=3)
    with pytest.raises(ValueError, match="max_time_s"):
        OMPLPlanner("RRTstar", max_time_s=0)
    with pytest.raises(ValueError, match="range_m"):
        OMPLPlanner("PRMstar", range_m=5.0)
    p = OMPLPlanner("RRTstar", max_time_s=0.2, range_m=8.0, goal_bias=0.1, rewire_factor=1.2)
    assert p.name == "ompl:RRTstar"


def test_ompl_bridge_unreachable():
    _ompl()
    ws = _world(WALL)
    res = make_planner("ompl:RRTstar", max_time_s=0.2).plan(problem(ws, 0))
    assert res.status != "found" and len(res.waypoints) == 0


@pytest.mark.slow
def test_rrt_star_matches_ompl_rrtstar(small):
    """Same collision model, same time budget: our RRT* median within 10 % of OMPL's."""
    _ompl()
    ours, theirs = [], []
    for s in range(3):
        pb = problem(small, s)
        ours.append(make_planner("rrt-star", max_iterations=None, max_time_s=0.5).plan(pb).length_m)
        r = make_planner("ompl:RRTstar", max_time_s=0.5).plan(pb)
        assert r.found
        theirs.append(r.length_m)
    assert np.median(ours) <= 1.10 * np.median(theirs)
    assert np.median(theirs) <= 1.10 * np.median(ours)
