"""Plans and flights to goal regions: grid planners end on the region, point goals are unchanged,
and the flown vehicle enters the region, stops inside and holds its heading."""

import numpy as np
import pytest

from ftastar.pipeline import prepare, result_json, run
from ftastar.vehicle.report import fly_plan, track_summary
from ftastar.world.scenario import scenario_from_dict

VEHICLE = {"model": "px210", "cruise_speed_m_s": 1.0289, "T_w_max": 230.0, "pitch_margin": 0.95}
POINT = {"name": "small", "world": {"size": [60, 50, 40], "resolution": 1.0, "obstacles": [
    {"type": "sphere", "center": [25, 22, 18], "radius": 8},
    {"type": "box", "min": [38, 5, 5], "max": [44, 30, 30]}]},
    "start": [5, 5, 5], "goal": [54, 44, 34], "vehicle": {"model": "px210"}}
REGION = {"name": "region", "world": {"size": [80, 60, 40], "resolution": 1.0, "obstacles": [
    {"type": "sphere", "center": [30, 25, 18], "radius": 8}]},
    "start": [5, 5, 10], "goal_region": {"type": "sphere", "centre": [65, 45, 25], "radius": 8},
    "vehicle": VEHICLE}

#: (grid cost, expansions) of the point-goal world above, from the kernel before goal sets (commit c35538a)
BEFORE = {"astar": (75.33537221500147, 1665), "ft-astar": (109.67637944966555, 28472),
          "ft-astar-risk": (172.54225283358798, 59670)}


@pytest.fixture(scope="module")
def point_setup():
    return prepare(scenario_from_dict(POINT))


@pytest.fixture(scope="module")
def region_setup():
    return prepare(scenario_from_dict(REGION))


@pytest.mark.parametrize("planner", list(BEFORE))
def test_point_goals_plan_exactly_as_before(point_setup, planner):
    res, _ = run(point_setup, planner)
    assert res.found and point_setup.problem.goal_region is None
    assert (res.stats["grid_cost"], res.expanded_nodes) == BEFORE[planner]
    assert np.array_equal(res.waypoints[-1], point_setup.problem.goal_m)
    assert "goal_region" not in result_json(point_setup, res, {"length_m": res.length_m}, with_samples=False)


def test_a_point_scenario_dumps_and_hashes_without_the_new_key():
    from ftastar.world.scenario import load_scenario

    sc = scenario_from_dict(POINT)
    assert "goal_region" not in sc.model_dump(mode="json")
    assert load_scenario("paper-6").content_hash() == "95f54e0d21cdf0cd"  # the hash before goal regions (c35538a)
    with_region = scenario_from_dict(REGION)
    assert with_region.model_dump(mode="json")["goal_region"]["type"] == "sphere"


@pytest.mark.parametrize("planner", ["astar", "ft-astar", "ft-astar-risk"])
def test_grid_planners_end_on_the_region(region_setup, planner):
    res, metrics = run(region_setup, planner)
    region = region_setup.problem.goal_region
    assert res.found
    end = res.waypoints[-1]
    assert region.contains(end)[0] and region_setup.world.is_free(end[None])[0]
    # only the last node is in the region: the search stopped on the first region voxel it reached
    assert not region.contains(res.waypoints[:-1]).any()
    j = result_json(region_setup, res, metrics, with_samples=False)
    assert j["goal_region"] == {"type": "sphere", "centre": [65.0, 45.0, 25.0], "radius": 8.0}
    assert j["goal_reached_m"] == pytest.approx(end.tolist())
    # the representative goal point is a free region voxel centre, nearest the start among them
    rep = region_setup.problem.goal_m
    assert region.contains(rep)[0]
    cand = region_setup.world.grid.voxel_to_world(region_setup.problem.goal_voxels().voxels())
    assert np.linalg.norm(rep - region_setup.problem.start_m) == pytest.approx(
        np.linalg.norm(cand - region_setup.problem.start_m, axis=1).min())


def test_astar_to_the_region_is_no_longer_than_to_any_region_point(region_setup):
    res, _ = run(region_setup, "astar")
    point = prepare(scenario_from_dict({k: v for k, v in REGION.items() if k != "goal_region"}
                                       | {"goal": region_setup.problem.goal_m.tolist()}))
    to_point, _ = run(point, "astar")
    assert res.stats["grid_cost"] <= to_point.stats["grid_cost"] + 1e-9


@pytest.fixture(scope="module")
def improved_flight(region_setup):
    res, _ = run(region_setup, "improved-ft-astar")
    return res, fly_plan(region_setup, res)


def test_improved_ft_astar_path_ends_in_the_region(region_setup, improved_flight):
    res, _ = improved_flight
    region = region_setup.problem.goal_region
    assert res.found and res.stats["search_used"] in ("paper", "risk")
    assert region.distance(res.samples[-1:])[0] <= 1e-9
    assert res.stats["goal_reached_m"] == pytest.approx(res.samples[-1].tolist())


def test_the_flight_enters_the_region_and_stays(region_setup, improved_flight):
    _, tr = improved_flight
    region = region_setup.problem.goal_region
    d = track_summary("improved-ft-astar", tr, {})
    assert d["reached_goal"] and d["arrived_in_region"]
    inside = region.contains(tr.position)
    first = int(np.argmax(inside))
    assert inside[first:].all() and not inside[:first].any()
    assert d["time_to_region_s"] == pytest.approx(tr.t[first])
    assert tr.t[-1] >= tr.t[first] + d["hold_window_s"] - tr.dt  # held for the whole window
    assert d["heading_var_after_arrival_deg2"] < 1.0
    assert d["position_var_after_arrival_m2"] < 10.0
    # it stopped: slow at the end, near the settle point, which lies inside
    assert np.linalg.norm(tr.nu[-1, :3]) < 0.1
    assert d["final_distance_to_settle_m"] < 0.5 and region.contains(np.array(d["settle_point_m"]))[0]


def test_a_start_inside_the_region_is_a_zero_length_plan():
    sc = dict(REGION, start=[64.0, 44.0, 24.0])
    setup = prepare(scenario_from_dict(sc))
    res, _ = run(setup, "improved-ft-astar")
    assert res.found and len(res.waypoints) == 1 and "inside the goal region" in res.message
    d = fly_plan(setup, res).to_dict()  # it holds where it is
    assert d["reached_goal"] and d["arrived_in_region"] and d["time_to_region_s"] == 0.0
    assert d["position_var_after_arrival_m2"] < 0.01 and d["heading_var_after_arrival_deg2"] < 0.01


def test_travel_time_to_a_region_is_the_min_over_its_voxels():
    from ftastar.planners.travel import travel_cost
    from ftastar.search import space_for

    sc = {"name": "current", "world": {"size": [30, 24, 16], "resolution": 1.0, "obstacles": [
        {"type": "sphere", "center": [14, 11, 8], "radius": 4}]}, "start": [3, 3, 8],
        "goal_region": {"type": "sphere", "centre": [25, 18, 9], "radius": 2.5}, "vehicle": VEHICLE,
        "currents": {"type": "uniform", "velocity": [-0.4, 0.2, 0.0]}}
    setup = prepare(scenario_from_dict(sc))
    problem = setup.problem
    cost, _, _ = travel_cost(problem, "time")
    space = space_for(problem.world)
    s = problem.world.grid.world_to_voxel(problem.start_m[None])[0]
    gs = problem.goal_voxels()
    region = space.search(s, None, cost, goal_set=gs)
    each = [space.search(s, t, cost).cost for t in gs.voxels()]
    assert region.status == "found" and gs.count > 10
    assert region.cost == pytest.approx(min(each), rel=1e-9)


def test_planners_without_goal_sets_say_where_they_planned_to(region_setup):
    from ftastar.pipeline import note_goal_region
    from ftastar.planners import PlanResult

    res = PlanResult("rrt", "found", np.vstack([region_setup.problem.start_m, region_setup.problem.goal_m]))
    note_goal_region(region_setup.problem, res, supported=False)
    assert res.stats["goal_reached_m"] == pytest.approx(region_setup.problem.goal_m.tolist())
    assert "nearest the start" in res.stats["goal_region_note"]


@pytest.mark.parametrize("region", [
    {"type": "sphere", "centre": [65, 45, 25], "radius": 8},
    {"type": "box", "min": [58, 38, 20], "max": [72, 52, 30]},
    {"type": "polygon", "xy": [[58, 38], [72, 40], [66, 54]], "z": [20, 30]},
])
def test_the_report_scenes_draw_the_goal_region_on_its_surface(region):
    """The plan report's scene draws the region (the replan page uses the same trace); its mesh lies on
    the region's surface (checked from the spec's own numbers, not the region object); a point goal
    draws none."""
    from ftastar.viz.report_scene import goal_region_trace, scene_figure

    setup = prepare(scenario_from_dict({**REGION, "goal_region": region}))
    fig = scene_figure(setup, {}, field=False)
    drawn = [t for t in fig.data if (t.meta or {}).get("role") == "goal_region"]
    assert len(drawn) == 1 and drawn[0].meta["kind"] == {"polygon": "prism"}.get(region["type"], region["type"])
    V = np.column_stack([drawn[0].x, drawn[0].y, drawn[0].z]).astype(np.float64)
    assert len(V) >= 6 and len(drawn[0].i) >= 8
    if region["type"] == "sphere":
        assert np.allclose(np.linalg.norm(V - np.array(region["centre"]), axis=1), region["radius"], atol=1e-4)
    elif region["type"] == "box":
        for d in range(3):
            assert set(np.round(V[:, d], 4)) == {region["min"][d], region["max"][d]}
    else:
        assert {tuple(v) for v in np.round(V[:, :2], 4)} == {tuple(map(float, p)) for p in region["xy"]}
        assert set(np.round(V[:, 2], 4)) == set(map(float, region["z"]))
    point = prepare(scenario_from_dict(POINT))
    assert goal_region_trace(point.problem) is None
    assert not [t for t in scene_figure(point, {}, field=False).data if (t.meta or {}).get("role") == "goal_region"]
