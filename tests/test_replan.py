"""The replanner: after an obstacle appears on the route the new path is valid, starts at the pose, and
incremental and from-scratch searches agree; a fixed start heading is honoured by the smoothing."""

import math

import numpy as np
import pytest

from ftastar.pipeline import prepare, run
from ftastar.planners.replan import Replanner
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.update import apply_map_change, change_box_of

SCENARIO = {"name": "replan-small", "world": {"size": [80, 80, 40], "resolution": 1.0, "obstacles": [
    {"type": "sphere", "center": [30, 40, 20], "radius": 8}]},
    "start": [5, 5, 20], "goal": [75, 75, 20], "start_heading_deg": 45,
    "vehicle": {"model": "px210", "cruise_speed_m_s": 1.0289, "T_w_max": 230.0}}


def _heading_error_deg(a, b):
    return abs(math.degrees(math.atan2(math.sin(a - b), math.cos(a - b))))


@pytest.fixture(scope="module")
def replans():
    """Both modes on the same update: first plan, then an obstacle on the route 40 m ahead, replan."""
    out = {}
    pos = ob = None
    for incremental in (True, False):
        setup = prepare(scenario_from_dict(SCENARIO))
        rp = Replanner(setup, "astar", incremental=incremental, budget_s=60)
        first = rp.replan(setup.problem.start_m, math.radians(45))
        if pos is None:  # the same pose and the same new obstacle for both modes
            pos = first.samples[20]
            ob = {"type": "sphere", "center": first.samples[100].tolist(), "radius": 5}
        new = obstacle_from_spec(ob)
        setup.world.obstacles.append(new)
        change = apply_map_change(setup.world, *change_box_of([new]))
        out[incremental] = (setup, first, rp.replan(pos, None, change), pos)
    return out


@pytest.mark.slow
def test_replan_after_an_obstacle_is_valid_and_agrees(replans):
    for incremental, (setup, first, res, pos) in replans.items():
        assert first.found and res.found, res.message
        assert res.stats["incremental"] is incremental
        assert setup.world.polyline_free(res.samples)
        assert np.allclose(res.samples[0], pos)
        for k in ("replan_time_s", "search_time_s", "expansions"):
            assert k in res.stats
    assert not replans[True][0].world.polyline_free(replans[True][1].samples)  # the old route meets the obstacle
    assert replans[True][2].stats["grid_cost"] == pytest.approx(replans[False][2].stats["grid_cost"], abs=1e-9)


@pytest.mark.slow
def test_improved_ft_astar_replan_starts_tangent_to_the_heading():
    setup = prepare(scenario_from_dict(SCENARIO))
    rp = Replanner(setup, "improved-ft-astar", incremental=True, budget_s=60)
    first = rp.replan(setup.problem.start_m, math.radians(45))
    assert first.found, first.message
    pos, heading = first.samples[20], float(first.headings_rad[20])
    ob = obstacle_from_spec({"type": "sphere", "center": first.samples[80].tolist(), "radius": 4})
    setup.world.obstacles.append(ob)
    res = rp.replan(pos, heading, apply_map_change(setup.world, *change_box_of([ob])))
    assert res.found, res.message
    assert setup.world.polyline_free(res.samples)
    assert np.allclose(res.samples[0], pos)
    d = res.samples[1] - res.samples[0]
    chord = math.atan2(d[1], d[0])  # a 0.5 m chord of an arc of radius >= rho turns by <= 0.5 / (2 rho)
    assert _heading_error_deg(float(res.headings_rad[0]), heading) < 1e-6
    assert _heading_error_deg(chord, heading) < 1.0 + math.degrees(0.5 / (2 * setup.limits.turning_radius_m))
    # the paper's own eq. 20 (w_dist = 0) has no incremental form: its greedy search runs from scratch
    assert res.stats["incremental"] is False and "w_dist = 0" in res.stats["incremental_fallback"]


def test_improved_ft_astar_honours_the_start_heading():
    sc = dict(SCENARIO, start_heading_deg=90, goal_heading_deg=0)
    setup = prepare(scenario_from_dict(sc))
    res, _ = run(setup, "improved-ft-astar")
    assert res.found, res.message
    assert _heading_error_deg(float(res.headings_rad[0]), math.radians(90)) < 1e-6
    assert _heading_error_deg(float(res.headings_rad[-1]), 0.0) < 1e-6


@pytest.mark.parametrize("planner, incremental", [("astar", True), ("astar", False), ("improved-ft-astar", True)])
def test_replan_to_a_goal_region_ends_in_the_region_at_its_cheapest_voxel(planner, incremental):
    """With a goal region the replanned path ends inside the region, at the voxel a goal-set search
    reaches first -- not at the region's representative point (its free voxel nearest the start)."""
    d = {**SCENARIO, "goal_region": {"type": "box", "min": [55, 20, 10], "max": [75, 75, 30]}}
    d.pop("goal")
    setup = prepare(scenario_from_dict(d))
    rp = Replanner(setup, planner, incremental=incremental, budget_s=60)
    pos = np.array([72.0, 5.0, 20.0])  # below the region's y = 20 face, far (24 m) from its point nearest the start
    res = rp.replan(pos, 0.0)
    assert res.found, res.message
    end = res.samples[-1]
    assert np.all(end >= [55 - 1e-9, 20 - 1e-9, 10 - 1e-9]) and np.all(end <= [75, 75, 30])
    # the region's face y = 20 is ~15 m from this pose: the path ends there, not at the representative point
    assert np.linalg.norm(setup.problem.goal_m - pos) > 22.0
    assert np.linalg.norm(end - pos) < 19.0
