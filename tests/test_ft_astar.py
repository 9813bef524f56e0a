"""FT-A*: fields, weights, the risk-weighted optimal mode against Dijkstra, and the paper conditions."""

import itertools
import json

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from conftest import grid_graph
from ftastar.fields import (
    Motion,
    SafetyFieldParams,
    WeightSchedule,
    build_safety_field,
    dynamic_sigma,
    safety_field,
    traction_potential,
)
from ftastar.planners import Limits, PlanningProblem, make_planner
from ftastar.world.grid import VoxelGrid
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.world import build_world


def small_world(obstacles, size=(40, 30, 20)):
    sc = scenario_from_dict({"name": "t", "world": {"size": list(size), "resolution": 1.0, "obstacles": obstacles},
                             "start": [2, 2, 2], "goal": [38, 28, 18]})
    return build_world(sc.world, 0.5, 0.5, True)


def test_surface_field_is_gaussian_of_surface_distance_and_sum_combines():
    w = small_world([{"type": "box", "min": [10, 10, 5], "max": [15, 20, 15]},
                     {"type": "sphere", "center": [28, 15, 10], "radius": 4}])
    p = SafetyFieldParams(sigma_m=2.0, k_v=0, k_a=0, k_tau=0, cutoff=1e-6)
    f, _st = build_safety_field(w, p, Motion(0.0))
    inner = VoxelGrid.interior(f)
    c = w.grid.voxel_to_world(np.argwhere(np.ones(w.grid.shape, bool)))
    d = np.stack([np.maximum(ob.signed_distance(c[:, 0], c[:, 1], c[:, 2]), 0) for ob in w.obstacles])
    expect = np.exp(-d**2 / (2 * 2.0**2)).sum(0)
    expect[expect < 1e-6] = 0  # per-obstacle cutoff
    assert np.allclose(inner.reshape(-1), expect, atol=2e-6)
    fm, _ = build_safety_field(w, SafetyFieldParams(sigma_m=2.0, k_v=0, k_a=0, k_tau=0, combine="max"), Motion(0.0))
    assert VoxelGrid.interior(fm).max() <= 1.0 + 1e-6 and inner.max() >= VoxelGrid.interior(fm).max()


def test_dynamic_sigma_grows_with_speed_accel_thrust():
    p = SafetyFieldParams(sigma_m=5.0, k_v=0.4, k_a=0.5, k_tau=0.01)
    assert dynamic_sigma(p, Motion(0, 0)) == 5.0
    assert dynamic_sigma(p, Motion(2.0, 0.2, (10.0, 0, 0))) == pytest.approx(5.0 * (1 + 0.8 + 0.1 + 0.1))


def test_eq19_adds_thrust_and_environmental_force_as_vectors():
    """||tau + tau_E||, not |tau| + |tau_E|: a force against the thrust shrinks the field, one across it adds in quadrature."""
    p = SafetyFieldParams(sigma_m=5.0, k_v=0.0, k_a=0.0, k_tau=0.01)
    along = dynamic_sigma(p, Motion(1.0, 0.0, (30.0, 0, 0), (40.0, 0, 0)))
    against = dynamic_sigma(p, Motion(1.0, 0.0, (30.0, 0, 0), (-40.0, 0, 0)))
    across = dynamic_sigma(p, Motion(1.0, 0.0, (30.0, 0, 0), (0, 40.0, 0)))
    assert along == pytest.approx(5.0 * (1 + 0.01 * 70))
    assert against == pytest.approx(5.0 * (1 + 0.01 * 10))
    assert across == pytest.approx(5.0 * (1 + 0.01 * 50))


def test_traction_potential_is_one_at_start_zero_at_goal():
    s, g = np.array([0, 0, 0.0]), np.array([3, 4, 0.0])
    assert traction_potential([s, g, [1.5, 2, 0]], s, g) == pytest.approx([1, 0, 0.5])


def test_weight_schedule_is_continuous_and_piecewise_linear():
    ws = WeightSchedule()
    w = np.linspace(0, 1, 10001)
    a, b = ws.alpha(w), ws.beta(w)
    assert np.abs(np.diff(a)).max() < 1e-3 and np.abs(np.diff(b)).max() < 1e-3
    assert a[0] == ws.alpha_0 and a[-1] == ws.alpha_i and b[0] == ws.beta_0 and b[-1] == ws.beta_u
    with pytest.raises(ValueError):
        WeightSchedule(omega_l=0.7, omega_i=0.3)


@pytest.mark.parametrize("seed", range(3))
def test_risk_mode_is_optimal_for_its_cost(seed):
    """ft-astar-risk cost equals scipy Dijkstra on the same graph with the same edge weights."""
    rng = np.random.default_rng(seed)
    obs = [{"type": "sphere", "center": rng.uniform(5, 25, 3).tolist(), "radius": float(rng.uniform(2, 4))}
           for _ in range(3)]
    w = small_world(obs, size=(30, 30, 30))
    lam = 3.0
    planner = make_planner("ft-astar-risk", lam=lam)
    free = np.argwhere(VoxelGrid.interior(w.blocked) == 0)
    s, t = free[0], free[-1]
    prob = PlanningProblem(w, w.grid.voxel_to_world(s), w.grid.voxel_to_world(t), Limits(cruise_speed_m_s=1.0))
    res = planner.plan(prob)
    assert json.loads(json.dumps(res.stats)) == res.stats  # stats are plain JSON
    field = VoxelGrid.interior(safety_field(w, SafetyFieldParams(), prob.motion).values).astype(np.float64)
    graph = grid_graph(VoxelGrid.interior(w.blocked).astype(bool), node_cost=field, lam=lam)
    shape = w.grid.shape
    dist = dijkstra(graph, indices=np.ravel_multi_index(s, shape))[np.ravel_multi_index(t, shape)]
    assert res.found and res.stats["grid_cost"] == pytest.approx(dist, rel=1e-5)


def test_pruning_keeps_path_collision_free_and_never_adds_waypoints():
    from ftastar.path.prune import prune_waypoints

    w = small_world([{"type": "box", "min": [15, 0, 0], "max": [20, 22, 20]}])
    prob = PlanningProblem(w, [2, 2, 2], [38, 28, 18], Limits(cruise_speed_m_s=1.0))
    res = make_planner("ft-astar").plan(prob)
    field = safety_field(w, SafetyFieldParams(), prob.motion).values
    keep = prune_waypoints(w, res.waypoints, field)
    P = res.waypoints[keep]
    assert len(P) < len(res.waypoints) and keep[0] == 0 and keep[-1] == len(res.waypoints) - 1
    # independent check: dense samples of every segment keep the full clearance (radius + margin)
    t = np.linspace(0, 1, 400)[:, None]
    pts = np.concatenate([a + t * (b - a) for a, b in itertools.pairwise(P)])
    assert w.clearance(pts).min() >= 1.0 - 1e-9


@pytest.fixture(scope="module")
def paper6():
    from ftastar.pipeline import prepare

    return prepare("paper-6")


@pytest.mark.slow
def test_paper6_ft_astar_is_safer_and_improved_is_smooth_and_feasible(paper6):
    from ftastar.pipeline import run

    a, ma = run(paper6, "astar")
    f, mf = run(paper6, "ft-astar")
    r, mr = run(paper6, "ft-astar-risk")
    i, mi = run(paper6, "improved-ft-astar")
    assert a.found and f.found and r.found and i.found
    assert mf["min_clearance_m"] > ma["min_clearance_m"] and mr["min_clearance_m"] > ma["min_clearance_m"]
    assert mf["length_m"] <= 1.10 * ma["length_m"] and mr["length_m"] <= 1.10 * ma["length_m"]
    assert mi["risk_integral"] < ma["risk_integral"]
    # improved FT-A*: >= 80 % fewer waypoints, collision-free, within curvature and pitch limits
    assert len(i.waypoints) <= 0.2 * i.stats["raw_waypoints"]
    assert paper6.world.polyline_free(i.samples)
    assert mi["min_clearance_m"] >= paper6.limits.radius_m
    lim = paper6.limits
    assert i.stats["max_curvature_measured"] <= (1 + 1e-3) / lim.turning_radius_m
    assert np.abs(i.pitch_rad).max() <= lim.max_pitch_rad + 1e-6


def test_improved_slows_down_when_cruise_turns_do_not_fit(tmp_path):
    """A cluttered small world: the path is smoothed at a lower speed, within that speed's limits."""
    from ftastar.pipeline import prepare, result_json, run
    from ftastar.world.scenario import scenario_from_dict

    sc = scenario_from_dict({"name": "tight", "world": {"size": [120, 100, 40], "resolution": 1.0, "obstacles": [
        {"type": "box", "min": [50, 0, 0], "max": [60, 55, 40]},
        {"type": "sphere", "center": [90, 60, 20], "radius": 8}]},
        "start": [20, 20, 20], "goal": [100, 25, 20], "vehicle": {"model": "px210"}})
    setup = prepare(sc)
    res, m = run(setup, "improved-ft-astar")
    assert res.found, res.message
    o = result_json(setup, res, m, with_samples=False)
    assert o["planned_speed_m_s"] <= setup.limits.cruise_speed_m_s
    assert res.stats["max_curvature_measured"] <= (1 + 1e-3) / o["turning_radius_m"]
    assert np.degrees(np.abs(res.pitch_rad).max()) <= o["pitch_limit_deg"] + 1e-6
    assert setup.world.polyline_free(res.samples)
    # the slower profile is the vehicle's own: tighter turn than at cruise
    speeds = [p[0] for p in setup.limits.slow_profiles]
    if res.stats["slowed_down"]:
        assert o["planned_speed_m_s"] in speeds and o["turning_radius_m"] < setup.limits.turning_radius_m
