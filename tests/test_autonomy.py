"""The closed loop on a wrong map (issue #16): blind flights hit what the chart missed, replanning does not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from contract import assert_contract, run_cli
from ftastar.autonomy import ReplanSettings, fly_with_replanning
from ftastar.pipeline import prepare
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.truth import build_truth_world, prior_raw_world

#: the prior chart is empty; the real sea has a wall across the straight route (passable round its ends)
WALL = {"type": "box", "min": [55.0, 20.0, 0.0], "max": [62.0, 60.0, 20.0]}
SIZE = [120, 80, 30]
START, GOAL = [8, 40, 10], [112, 40, 10]


def _scenario(truth_obstacles, name="wall", planner="improved-ft-astar"):
    d = {"name": name, "world": {"size": SIZE, "resolution": 1.0, "obstacles": []},
         "start": START, "goal": GOAL, "planner": {"name": planner}}
    if truth_obstacles is not None:
        d["truth"] = {"obstacles": truth_obstacles}
    return scenario_from_dict(d)


def _fly(sc, **kw):
    setup = prepare(sc)
    truth = build_truth_world(sc) or prior_raw_world(sc)
    return setup, truth, fly_with_replanning(setup, truth, ReplanSettings(**kw))


@pytest.fixture(scope="module")
def wall_flights():
    sc = _scenario([WALL])
    return {mode: _fly(sc, replan=mode == "replan", seed=3) for mode in ("blind", "replan")}


def test_blind_flight_hits_the_missing_wall(wall_flights):
    _, truth, f = wall_flights["blind"]
    assert f.collided and not f.reached_goal and f.reason == "collision"
    # the first contact is judged against the real surface: the hull sphere reaches the wall face
    assert truth.clearance(f.collision_point[None, :])[0] < f.body_radius_m
    assert 55.0 - 2.0 < f.collision_point[0] < 62.0
    assert f.replans == 0 and f.pings == 0


def test_replanning_senses_the_wall_and_goes_round(wall_flights):
    setup, _truth, f = wall_flights["replan"]
    assert f.reached_goal, f.reason
    assert not f.collided
    # the whole flown track keeps the hull off the real wall (independent oracle: the box's own distance)
    P = f.eta[:, :3]
    lo, hi = np.array(WALL["min"]), np.array(WALL["max"])
    gap = np.maximum(np.maximum(lo - P, P - hi), 0.0)
    d_box = np.sqrt((gap ** 2).sum(axis=1))
    assert d_box.min() >= f.body_radius_m
    assert f.min_clearance_flown_m == pytest.approx(d_box.min(), abs=1e-6)
    assert f.replans >= 1
    assert len(f.sensed_points_m) > 0
    # sensed voxels lie on the real wall (the sonar sees the truth, not the prior)
    S = f.sensed_points_m
    gap = np.maximum(np.maximum(lo - S, S - hi), 0.0)
    assert np.sqrt((gap ** 2).sum(axis=1)).max() <= np.sqrt(3) * 0.5 + 1e-9
    # every replanned path was free in the map the vehicle had when it was made
    for e in f.events:
        assert e.found and len(e.samples) > 1
        assert np.allclose(e.samples[0], e.position_m, atol=1.0) or setup.world.is_free(e.samples[:1])[0]
    d = f.to_dict()
    for key in ("reached_goal", "collided", "min_clearance_flown_m", "replans", "replan_time_s", "distance_flown_m",
                "time_to_goal_s", "map_errors", "history"):
        assert key in d
    assert d["replan_time_s"]["p50"] is not None and d["replans"] == len(d["history"])


def test_a_right_prior_needs_no_replan():
    sc = _scenario(None, name="right-prior")
    _, _, f = _fly(sc, replan=True, seed=0)
    assert f.reached_goal and not f.collided
    assert f.replans == 0
    assert f.pings > 10


def test_same_seed_same_flight(wall_flights):
    _, _, f1 = wall_flights["replan"]
    _, _, f2 = _fly(_scenario([WALL]), replan=True, seed=3)
    assert f1.replans == f2.replans
    assert np.array_equal(f1.t, f2.t) and np.array_equal(f1.eta, f2.eta)


@pytest.fixture(scope="module")
def scenario_files(tmp_path_factory):
    import yaml

    d = tmp_path_factory.mktemp("loop")
    out = {}
    wall = {"name": "wall", "world": {"size": SIZE, "obstacles": []}, "start": START, "goal": GOAL,
            "truth": {"obstacles": [WALL]}}
    closed = {**wall, "name": "closed", "truth": {"obstacles": [{"type": "box", "min": [55, -1, -1], "max": [62, 81, 31]}]}}
    for name, sc in (("wall", wall), ("closed", closed)):
        p = d / f"{name}.yaml"
        p.write_text(yaml.safe_dump(sc))
        out[name] = str(p)
    return out


def test_cli_replan_json(scenario_files):
    proc = run_cli(["track", scenario_files["wall"], "--replan", "--planner", "improved-ft-astar", "--json"])
    assert proc.returncode == 0, proc.stdout.decode()[-2000:]
    obj = json.loads(proc.stdout)
    assert obj["reached_goal"] and not obj["collided"] and obj["replans"] >= 1
    assert obj["map_errors"]["n_missing"] == 1
    assert obj["planner"] == "improved-ft-astar"


def test_a_grid_path_the_vehicle_cannot_climb_is_not_flown_into_the_wall(scenario_files):
    # A* ignores the climb limit: its replanned paths climb the wall faster than the vehicle can;
    # the loop predicts the contact and holds instead of flying into the wall
    proc = run_cli(["track", scenario_files["wall"], "--replan", "--planner", "astar", "--json"])
    obj = json.loads(proc.stdout)
    assert not obj["collided"]
    if not obj["reached_goal"]:
        assert proc.returncode == 3 and "holding" in obj["reason"]


def test_cli_blind_collision_exit_4(scenario_files):
    proc = run_cli(["track", scenario_files["wall"], "--blind", "--planner", "astar", "--json"])
    assert proc.returncode == 4
    assert json.loads(proc.stdout)["collided"] is True


def test_cli_no_way_through_is_exit_3(scenario_files):
    proc = run_cli(["track", scenario_files["closed"], "--replan", "--planner", "astar"])
    out = proc.stdout.decode()
    assert proc.returncode == 3, out + proc.stderr.decode()
    assert "no path in the updated map" in out


@pytest.mark.parametrize("args, field", [
    (["--sensor", "fls-default"], "--sensor"),
    (["--replan", "--sensor", "no-such-sonar"], "sensor"),
    (["--replan", "--planner", "astar", "--planner", "rrt"], "--planner"),
])
def test_cli_loop_bad_input(scenario_files, args, field):
    assert_contract(run_cli(["track", scenario_files["wall"], *args]), code=2, names=field)


def test_replan_page_shows_prior_truth_sensed_and_each_replan(wall_flights, tmp_path):
    from ftastar.viz.replan_report import replan_figure, write_replan_report

    setup, truth, f = wall_flights["replan"]
    fig = replan_figure(setup, truth, f)
    roles = [getattr(t, "meta", None) and t.meta.get("role") for t in fig.data]
    assert roles.count("replan") == f.replans and "sensed" in roles and "prior_plan" in roles
    # one slider step per replan, plus the prior plan and "all"
    assert len(fig.layout.sliders[0].steps) == f.replans + 2
    out = write_replan_report(tmp_path / "replan.html", setup, truth, f)
    text = out.read_text()
    assert "Replanning: wall" in text and "collided with the truth: no" in text


def test_a_wall_sensed_before_departure_is_left_in_another_direction():
    """The first ping (t = 0) shows a wall just ahead of the first plan's heading, too close to turn
    away from at the turning radius; the scenario leaves the start heading free, so the vehicle
    leaves in another direction instead of holding at the start.  The start is 18 m from the
    world's west edge: a departure turn (turning radius 12.1 m) needs that room, as the planner
    does not keep the hull off the world's boundary (docs/next-steps.md)."""
    near_wall = {"type": "box", "min": [25.0, 22.0, 0.0], "max": [27.0, 80.0, 30.0]}
    sc = scenario_from_dict({"name": "near-wall", "world": {"size": SIZE, "resolution": 1.0, "obstacles": []},
                             "start": [18, 40, 10], "goal": GOAL, "planner": {"name": "improved-ft-astar"},
                             "truth": {"obstacles": [near_wall]}})
    _setup, _truth, f = _fly(sc, seed=1)
    assert f.replans >= 1
    first = f.events[0]
    assert first.t_s == 0.0 and np.isnan(first.heading_rad) and first.found, first.message
    assert f.reached_goal and not f.collided, f.reason
    # it went round the open end of the wall (y < 22), not through it
    P = f.eta[:, :3]
    assert P[(P[:, 0] > 24.0) & (P[:, 0] < 28.0), 1].max() < 22.0 - f.body_radius_m


def test_a_phantom_of_the_chart_is_refuted_and_a_real_obstacle_is_not():
    """The chart holds a real box beside the route and a sphere on it that is not there; the sonar
    sees through the sphere (free beams deep inside it) and the map drops it, while the real box,
    whose face the beams end on, stays charted."""
    real = {"type": "box", "min": [75.0, 45.0, 0.0], "max": [85.0, 55.0, 20.0]}
    phantom = {"type": "sphere", "center": [55.0, 40.0, 10.0], "radius": 6.0}
    d = {"name": "phantom", "world": {"size": SIZE, "resolution": 1.0, "obstacles": [real, phantom]},
         "start": START, "goal": GOAL, "planner": {"name": "improved-ft-astar"}, "truth": {"obstacles": [real]}}
    sc = scenario_from_dict(d)
    setup, _truth, f = _fly(sc, seed=2)
    assert f.reached_goal and not f.collided, f.reason
    assert [r["index"] for r in f.refuted] == [1]
    from ftastar.cli.track_replan import summary_lines

    assert f.to_dict()["refuted_obstacles"][0]["index"] == 1
    assert any("refuted by the sonar: 1 of the chart's obstacles (index 1)" in line for line in summary_lines(f.to_dict()))
    # the vehicle's map no longer blocks the phantom's centre; the real box is still blocked
    assert bool(setup.world.is_free(np.array([[55.0, 40.0, 10.0]]))[0])
    assert not bool(setup.world.is_free(np.array([[80.0, 50.0, 10.0]]))[0])
    _, _, kept = _fly(sc, seed=2, refute_phantoms=False)
    assert kept.refuted == []


def test_boxed_in_the_vehicle_backs_off_astern_and_goes_round():
    """The start heading is fixed (east) and the first ping shows a wall 7 m ahead, too close to turn
    away from: the vehicle backs off astern on its heading, then replans round the wall's open end."""
    from ftastar.autonomy.loop import REASON_BACKED_OFF

    wall = {"type": "box", "min": [37.0, 22.0, 0.0], "max": [39.0, 80.0, 30.0]}
    d = {"name": "boxed-in", "world": {"size": SIZE, "resolution": 1.0, "obstacles": []},
         "start": [30, 40, 10], "goal": GOAL, "start_heading_deg": 0.0, "planner": {"name": "improved-ft-astar"},
         "truth": {"obstacles": [wall]}}
    _setup, _truth, f = _fly(scenario_from_dict(d), seed=1)
    assert [e.reason for e in f.events].count(REASON_BACKED_OFF) >= 1
    assert f.reached_goal and not f.collided, f.reason
    assert f.nu[:, 0].min() < -0.2  # astern
    assert f.eta[:, 0].min() < 30.0 - 10.0  # backed off about a turning radius behind the start
    P = f.eta[:, :3]
    assert P[(P[:, 0] > 36.0) & (P[:, 0] < 40.0), 1].max() < 22.0 - f.body_radius_m  # round the open end


def test_a_path_found_after_the_last_budget_is_taken_not_dropped():
    """Every replan overruns a tiny budget (and its escalations); the path the replanner found late
    is still taken (and then judged like any replan), not dropped for a hold with a path in hand."""
    _setup, _truth, f = _fly(_scenario([WALL], name="late", planner="astar"), seed=3, budget_s=1e-6,
                             incremental=False)
    first = f.events[0]
    assert first.found and first.stats.get("accepted_after_budget") and first.stats.get("late_found")
    assert first.replan_time_s > 1e-6 and "over its" in first.message
    assert "budget" not in f.reason  # whatever ends the flight, it is not the budget


def test_contact_horizon_counts_metres_flown():
    from ftastar.autonomy.loop import CONTACT_HORIZON_TURNING_RADII, _within, contact_horizon_m

    flown = np.array([0.0, 1.0, 2.5, 4.0, 10.0, 30.0])
    assert _within(flown, 0, 4.0) == 4  # samples 0..3 lie within 4 m of sample 0
    assert _within(flown, 2, 7.5) == 5
    assert _within(flown, 0, 1e9) == len(flown)
    setup = prepare(_scenario(None))
    assert contact_horizon_m(setup) == pytest.approx(CONTACT_HORIZON_TURNING_RADII * setup.limits.turning_radius_m)


@pytest.mark.slow
def test_a_contact_predicted_far_ahead_is_flown_towards_not_backed_off_from():
    """Study world 53 (boundary field on): the replanned path's simulated flight grazes a sensed surface
    170 m ahead, at the final approach. Before the contact horizon the vehicle backed off twice from
    that and held 110 m short of the goal; now it flies on and replans when the contact comes near."""
    from ftastar.autonomy.loop import REASON_BACKED_OFF
    from ftastar.experiments.generator import generate

    g = generate({"size": [150.0, 150.0, 60.0], "obstacles": 30, "size_range": [6.0, 20.0], "boundary_field": True,
                  "map_error": {"drop_fraction": 0.3, "shift_fraction": 0.1, "shift_m": 10.0}}, 53)
    sc = g.scenario.model_copy(update={"planner": g.scenario.planner.model_copy(update={"name": "improved-ft-astar"})})
    _setup, _truth, f = _fly(sc, seed=0)
    assert f.reached_goal and not f.collided, f.reason
    assert REASON_BACKED_OFF not in [e.reason for e in f.events]


def test_a_failed_replan_reports_what_its_fallbacks_said():
    from ftastar.autonomy.escape import ReplanEvent

    ev = ReplanEvent(1.0, np.zeros(3), 0.0, "path blocked in the updated map", "failed", False, 0.1, 0.0, 0.0,
                     "smoothing failed", {"full_plan_failure": "no path", "rescue_failure": "limit: time"},
                     np.zeros((0, 3)))
    d = ev.to_dict()
    assert d["full_plan_failure"] == "no path" and d["rescue_failure"] == "limit: time"
    ok = ReplanEvent(1.0, np.zeros(3), 0.0, "x", "found", True, 0.1, 0.0, 5.0, "", {}, np.zeros((2, 3)))
    assert "rescue_failure" not in ok.to_dict()

