"""Closed-loop flights judged honestly: no heading oscillation below cruise, arrival, collision, trajectory file."""

from __future__ import annotations

import csv
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from ftastar.errors import EXIT_NO_PATH, EXIT_OK, EXIT_TRACK, InputError
from ftastar.vehicle import KNOT_M_S, ControllerGains, px210, simulate_tracking, vehicle_from_config
from ftastar.vehicle.guidance import controller_settings
from ftastar.vehicle.report import (
    TRAJECTORY_COLUMNS,
    check_goal_tolerance,
    fly_plan,
    summary_line,
    track_exit_code,
    track_summary,
    write_track_files,
    write_trajectory_csv,
)
from ftastar.vehicle.result import SETTLE_S, YAW_SATURATION_FRACTION, yaw_rate_saturation_time

DS = 0.5  # path sample spacing, m


@pytest.fixture(scope="module")
def auv():
    return px210()


def leg(direction_deg: float, length: float, z: float = 20.0) -> np.ndarray:
    """A straight leg from the origin in the horizontal direction ``direction_deg``, sampled every DS."""
    a = math.radians(direction_deg)
    s = np.arange(0.0, length + DS / 2, DS)
    return np.column_stack([s * math.cos(a), s * math.sin(a), np.full_like(s, z)])


def wrapped_deg(a):
    return np.degrees(np.angle(np.exp(1j * np.asarray(a))))


# ---------------------------------------------------------------------------
# 1. heading oscillation below cruise (issue #12)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("speed_kn", [1, 2, 3, 4])
def test_straight_legs_settle_without_heading_oscillation(auv, speed_kn):
    """8 directions; the vehicle starts 2 m to the left of the leg, 10 deg off its heading."""
    speed = speed_kn * KNOT_M_S
    r_lim = auv.max_yaw_rate_rad_s
    for direction in range(0, 360, 45):
        a = math.radians(direction)
        path = leg(direction, max(150.0, speed * (SETTLE_S + 120.0)))
        x0 = [-2.0 * math.sin(a), 2.0 * math.cos(a), 20.0, a + math.radians(10.0), speed, 0.0, 0.0, 0.0]
        res = simulate_tracking(auv, path, speed_m_s=speed, initial_state=x0)
        assert res.reached_goal, (direction, res.reason)
        settled = res.t >= SETTLE_S
        err = wrapped_deg(res.eta[settled, 3] - a)
        assert np.ptp(err) < 1.0, (speed_kn, direction, np.ptp(err))
        assert np.abs(res.nu[settled, 3]).max() < YAW_SATURATION_FRACTION * r_lim
        # the metrics say the same
        assert res.straight_settled.any()
        np.testing.assert_array_equal(res.straight_settled, settled)
        assert res.heading_oscillation_deg == pytest.approx(np.ptp(err))
        assert yaw_rate_saturation_time(res.t, res.nu[:, 3], r_lim, mask=res.straight_settled) == 0.0
        d = res.to_dict()
        assert d["heading_oscillation_deg"] < 1.0


def test_sideslip_compensation_keeps_the_steady_turn_on_the_arc(auv):
    """On an arc the model's steady sideslip is commanded: the flown radius matches, and better than without."""
    radius = 3.0 * auv.min_turning_radius_m()
    th = np.arange(0.0, 1.5 * math.pi, DS / radius)
    path = np.column_stack([radius * np.sin(th), radius * (1 - np.cos(th)), np.zeros_like(th)])
    on = simulate_tracking(auv, path)
    off = simulate_tracking(auv, path, gains=ControllerGains.for_vehicle(auv, sideslip_compensation=False))
    late = on.t > 30.0
    assert on.reached_goal and off.reached_goal
    assert on.cross_track_error_m[late].max() < 0.25
    assert on.cross_track_error_m[late].max() < off.cross_track_error_m[off.t > 30.0].max()
    assert np.median(on.nu[late, 1]) < 0.0  # skids outwards of the left turn, as the steady turn says


def test_yaw_rate_saturation_time_counts_samples_within_two_percent_of_the_limit():
    t = np.arange(6) * 0.5
    r = np.array([0.0, 0.99, -1.0, 0.97, 1.0, 1.0])
    assert yaw_rate_saturation_time(t, r, 1.0) == pytest.approx(1.5)  # samples 1, 2, 4 (the last has no interval)
    assert yaw_rate_saturation_time(t, r, 1.0, mask=[True, True, False, True, True, True]) == pytest.approx(1.0)
    assert yaw_rate_saturation_time(t[:1], r[:1], 1.0) == 0.0


def test_a_raw_corner_reports_its_time_at_the_yaw_rate_limit(auv):
    s = np.arange(0.0, 80.0, DS)
    path = np.vstack([np.column_stack([s, 0 * s, 0 * s]), np.column_stack([0 * s + 80.0, s, 0 * s])])
    res = simulate_tracking(auv, path)
    sat = res.max_yaw_rate_saturation_s
    assert sat > 1.0
    assert sat == pytest.approx(yaw_rate_saturation_time(res.t, res.nu[:, 3], auv.max_yaw_rate_rad_s))
    assert res.to_dict()["max_yaw_rate_saturation_s"] == pytest.approx(sat)


# ---------------------------------------------------------------------------
# 2. arrival and collisions
# ---------------------------------------------------------------------------
def test_a_goal_the_vehicle_cannot_meet_is_missed_at_once_not_orbited(auv):
    """A 90 deg corner 3 m before the goal: the vehicle overshoots; with 0.5 m tolerance it cannot arrive."""
    s = np.arange(0.0, 60.0, DS)
    s2 = np.arange(0.0, 3.0 + DS / 2, DS)
    path = np.vstack([np.column_stack([s, 0 * s, 0 * s]), np.column_stack([0 * s2 + 60.0, s2, 0 * s2])])
    res = simulate_tracking(auv, path, goal_tolerance_m=0.5)
    assert not res.reached_goal and res.reason == "missed goal"
    assert res.goal_miss_m > 0.5
    assert res.t[-1] < 2.0 * res.path_length_m / auv.cruise_speed_m_s  # stopped at the goal plane
    assert np.isnan(res.time_to_goal_s)
    d = res.to_dict()
    assert d["goal_miss_m"] == pytest.approx(res.goal_miss_m) and d["goal_tolerance_m"] == 0.5
    assert "goal plane" in summary_line(track_summary("astar", res, {}))
    # the same path with a tolerance the turn allows is reached where the goal plane is crossed
    ok = simulate_tracking(auv, path, goal_tolerance_m=1.5 * res.goal_miss_m)
    assert ok.reached_goal and ok.goal_miss_m <= 1.5 * res.goal_miss_m


def test_a_tight_tolerance_on_a_straight_path_is_met_at_the_goal_plane(auv):
    res = simulate_tracking(auv, leg(30.0, 100.0), goal_tolerance_m=0.05)
    assert res.reached_goal and res.goal_miss_m <= 0.05


def test_collision_is_a_failure_with_time_and_point(auv):
    path = leg(0.0, 120.0, z=0.0)
    centre = np.array([60.0, 1.0, 0.0])

    def clearance(points):
        return np.linalg.norm(points - centre, axis=1) - 3.0

    res = simulate_tracking(auv, path, clearance_fn=clearance)
    assert not res.reached_goal and res.reason == "collision"
    first = int(np.flatnonzero(clearance(res.position) < 0)[0])
    assert res.collision_time_s == res.t[first]
    np.testing.assert_array_equal(res.collision_point, res.position[first])
    assert clearance(res.position[first - 1:first]) >= 0
    assert res.min_clearance_flown_m < 0 and math.isnan(res.time_to_goal_s)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["reason"] == "collision" and d["reached_goal"] is False
    assert d["collision_time_s"] == pytest.approx(res.collision_time_s)
    assert d["collision_point"] == pytest.approx(list(res.collision_point))
    assert track_exit_code(True, d) == EXIT_TRACK
    assert "collision" in summary_line({**d, "planner": "x"})


def test_track_exit_codes():
    assert track_exit_code(False, {"reached_goal": False}) == EXIT_NO_PATH
    assert track_exit_code(True, {"reached_goal": True}) == EXIT_OK
    assert track_exit_code(True, {"reached_goal": False}) == EXIT_TRACK


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), True, "2"])
def test_goal_tolerance_must_be_a_positive_distance(auv, bad):
    with pytest.raises(InputError, match="--goal-tolerance"):
        check_goal_tolerance(bad)
    with pytest.raises(InputError, match="goal_tolerance_m"):
        simulate_tracking(auv, leg(0.0, 20.0), goal_tolerance_m=bad)


# ---------------------------------------------------------------------------
# trajectory.csv
# ---------------------------------------------------------------------------
def test_trajectory_csv_round_trips_the_track_result(auv, tmp_path):
    path = leg(45.0, 60.0)
    path[:, 2] += np.linspace(0.0, 5.0, len(path))  # climbing
    res = simulate_tracking(auv, path, record_every=3)
    out = write_trajectory_csv(res, tmp_path / "trajectory.csv")
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == TRAJECTORY_COLUMNS
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (len(res.t), 9)
    np.testing.assert_array_equal(data[:, 0], res.t)
    np.testing.assert_array_equal(data[:, 1:4], res.position)
    np.testing.assert_allclose(np.radians(data[:, 4]), np.unwrap(res.eta[:, 3]), rtol=0, atol=1e-12)
    u, v, w, r = res.nu.T
    np.testing.assert_allclose(data[:, 5], np.degrees(np.arctan2(w, np.hypot(u, v))), atol=1e-12)
    np.testing.assert_allclose(data[:, 6], np.linalg.norm(res.nu[:, :3], axis=1), rtol=1e-14)
    np.testing.assert_allclose(data[:, 7], np.degrees(r), rtol=1e-14)
    np.testing.assert_array_equal(data[:, 8], res.cross_track_error_m)
    assert data[:, 5].max() > 1.0  # the climb shows
    via_numpy = np.genfromtxt(out, delimiter=",", names=True)
    assert via_numpy.dtype.names == TRAJECTORY_COLUMNS
    np.testing.assert_array_equal(via_numpy["cross_track_m"], res.cross_track_error_m)
    assert not list(tmp_path.glob("*.part*"))


def test_write_track_files_names_one_csv_per_flight(auv, tmp_path):
    res = simulate_tracking(auv, leg(0.0, 30.0))
    files = write_track_files(tmp_path / "o", {"reached_goal": True, "x": np.float64(1.5)},
                              {"astar": res, "ft-astar": res}, main="ft-astar")
    names = sorted(f.name for f in files)
    assert names == ["track.json", "trajectory-astar.csv", "trajectory.csv"]
    assert json.loads((tmp_path / "o" / "track.json").read_text())["x"] == 1.5


# ---------------------------------------------------------------------------
# controller settings from the scenario
# ---------------------------------------------------------------------------
def test_controller_settings_from_the_scenario_reach_the_flight(auv, tmp_path):
    from ftastar.pipeline import prepare

    scen = {"name": "ctl", "world": {"size": [80, 40, 20], "resolution": 1.0, "obstacles": []},
            "start": [10, 20, 10], "goal": [70, 20, 10],
            "vehicle": {"model": "px210", "controller": {"wn_yaw": 0.7, "sideslip_compensation": False,
                                                         "lookahead_m": 12.0}}}
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(scen))
    setup = prepare(p)
    assert setup.vehicle == auv  # controller settings are not vehicle overrides
    th = np.arange(0.0, math.pi, DS / 30.0)
    path = np.column_stack([10 + 30 * np.sin(th), 30 * (1 - np.cos(th)), np.full_like(th, 10.0)])
    plan = SimpleNamespace(samples=path, stats={"planned_speed_m_s": 2 * KNOT_M_S})
    flown = fly_plan(setup, plan, 2.0)
    expected_gains = ControllerGains.for_vehicle(auv, lookahead_m=12.0, speed_m_s=2 * KNOT_M_S, wn_yaw=0.7,
                                                 sideslip_compensation=False)
    expected = simulate_tracking(auv, path, gains=expected_gains, clearance_fn=setup.world.clearance)
    default = simulate_tracking(auv, path, speed_m_s=2 * KNOT_M_S, clearance_fn=setup.world.clearance)
    assert flown.lookahead_m == 12.0
    np.testing.assert_array_equal(flown.eta, expected.eta)
    assert flown.eta.shape != default.eta.shape or not np.allclose(flown.eta, default.eta)  # settings matter


@pytest.mark.parametrize("section,field", [
    ({"bogus": 1}, "vehicle.controller.bogus"),
    ({"wn_yaw": -1.0}, "vehicle.controller.wn_yaw"),
    ({"slowdown_m": -5}, "vehicle.controller.slowdown_m"),
    ({"zeta_yaw": "stiff"}, "vehicle.controller.zeta_yaw"),
    ({"sideslip_compensation": "yes"}, "vehicle.controller.sideslip_compensation"),
    ({"speed_m_s": 1.0}, "vehicle.controller.speed_m_s"),
    ([1, 2], "vehicle.controller"),
])
def test_bad_controller_settings_name_the_key(section, field):
    with pytest.raises(InputError) as info:
        controller_settings(section)
    assert info.value.field == field
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        vehicle_from_config({"model": "px210", "controller": section})


def test_track_out_writes_the_trajectory_csv(tmp_path):
    from contract import run_cli

    scen = {"name": "open", "world": {"size": [80, 40, 20], "resolution": 1.0, "obstacles": []},
            "start": [10, 12, 10], "goal": [70, 28, 10], "vehicle": {"model": "px210"},
            "planner": {"name": "astar"}}
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(scen))
    out = tmp_path / "o"
    proc = run_cli(["track", str(p), "--out", str(out), "--goal-tolerance", "3"])
    assert proc.returncode in (EXIT_OK, EXIT_TRACK), proc.stderr.decode()
    obj = json.loads((out / "track.json").read_text())
    assert track_exit_code(True, obj) == proc.returncode
    data = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    assert data.dtype.names == TRAJECTORY_COLUMNS
    assert data["t_s"][0] == 0.0 and data["t_s"][-1] == pytest.approx(obj["sim_time_s"])
    assert data["cross_track_m"].max() == pytest.approx(obj["max_cross_track_error_m"])
    assert not list(out.glob("*.part*"))
