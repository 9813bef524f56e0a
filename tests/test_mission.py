"""Planning missions: a survey around a GeoJSON no-go zone, leg rows and their estimates, heading continuity."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from pyproj import Transformer

from ftastar.errors import InputError
from ftastar.mission import mission_from_dict, plan_mission

LAT0, LON0 = 42.0, -70.0
AEQD = f"+proj=aeqd +lat_0={LAT0} +lon_0={LON0} +datum=WGS84 +units=m"
TO_LL = Transformer.from_crs(AEQD, "EPSG:4326", always_xy=True)
NOGO_XY = [(28, 22), (44, 22), (44, 40), (28, 40)]
WORLD = {"size": [72, 64, 24], "origin": [0, 0, -24]}


def _ll(x, y):
    lon, lat = TO_LL.transform(x, y)
    return [float(lat), float(lon)]


@pytest.fixture(scope="module")
def survey_mission(tmp_path_factory):
    d = tmp_path_factory.mktemp("mission")
    ring = [list(TO_LL.transform(x, y)) for x, y in NOGO_XY]
    (d / "nogo.geojson").write_text(json.dumps({"type": "Feature", "properties": {"name": "wreck"},
                                                "geometry": {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}}))
    m = mission_from_dict({
        "name": "nogo", "world": WORLD, "datum": {"lat": LAT0, "lon": LON0, "surface_z_m": 0.0},
        "start": {"point": [4, 4, -10], "bearing_deg": 90},
        "no_go": [{"type": "polygon", "geojson": "nogo.geojson"}],
        "legs": [
            {"type": "goto", "latlon": [*_ll(14, 8), 10.0], "name": "in"},
            {"type": "survey", "polygon_latlon": [_ll(12, 14), _ll(60, 14), _ll(60, 50), _ll(12, 50)], "depth_m": 10,
             "line_spacing_m": 12, "line_heading_deg": 90, "name": "box"},
            {"type": "loiter", "mode": "hold", "duration_s": 30},
            {"type": "surface", "speed_m_s": 1.0},
        ]}, str(d / "m.yaml"))
    return plan_mission(m)


def test_mission_path_never_enters_the_no_go_zone(survey_mission):
    r = survey_mission
    assert r.found
    zone = shapely.Polygon(NOGO_XY)  # whole water column
    inside = shapely.contains(zone, shapely.points(r.samples[:, :2]))
    assert not inside.any()
    assert r.samples[:, :2].min() >= 0 and (r.samples[:, :2] <= np.array(WORLD["size"][:2])).all()


def test_survey_lines_split_around_the_zone_and_rows_follow_the_legs(survey_mission):
    r = survey_mission
    kinds = [leg.kind for leg in r.legs]
    assert kinds == ["goto", "transit", "survey", "loiter", "surface"]
    survey = r.legs[2]
    assert survey.status == "partial" and survey.details["blocked_length_m"] > 0
    assert survey.details["line_bearing_deg"] == pytest.approx(90.0)
    assert survey.details["lines"] == 3
    assert survey.details["detours"] >= 1
    # every sample's row; rows in order; piece ends flagged
    assert np.all(np.diff(r.leg_index) >= 0) and set(r.leg_index) == {0, 1, 2, 3, 4}
    assert r.waypoint[0] and r.waypoint[-1]
    assert np.all(np.diff(r.t_s) >= 0)


def test_leg_estimates_are_length_over_speed_and_power_times_time(survey_mission):
    r = survey_mission
    power = r.setup.vehicle.power_w
    for leg in r.legs:
        S = r.samples[r.leg_index == leg.index]
        if leg.kind == "loiter":  # hold: no motion, the hotel load for the duration
            assert leg.length_m == 0 and leg.time_s == pytest.approx(30.0)
            assert leg.energy_j == pytest.approx(float(power(0.0)) * 30.0)
            continue
        assert leg.time_s == pytest.approx(leg.length_m / leg.speed_m_s)
        assert leg.energy_j == pytest.approx(float(power(leg.speed_m_s)) * leg.time_s)
        assert 0 < leg.min_clearance_m <= float(r.setup.world.clearance(S).min()) + 1e-9
    assert r.legs[-1].speed_m_s == 1.0
    assert r.samples[-1, 2] > -2.0  # surfaced: the shallowest free voxel
    assert r.time_s == pytest.approx(r.t_s[-1])
    obj = r.to_json()
    json.dumps(obj, allow_nan=False)
    assert len(obj["samples_latlon"]) == len(r.samples) and obj["legs"][2]["kind"] == "survey"


def test_export_track_is_multi_leg(survey_mission):
    tr = survey_mission.export_track()
    assert tr.leg_names == [leg.name for leg in survey_mission.legs]
    assert len(tr.xyz) == len(tr.t_s) == len(tr.leg) == len(tr.waypoint)
    assert tr.frame is not None


def test_transits_start_along_the_previous_heading_when_the_planner_honours_it():
    m = mission_from_dict({
        "name": "heading", "world": {"size": [90, 80, 20], "origin": [0, 0, -20]}, "planner": "hybrid-ft-astar",
        "heading_joins": False,  # the planner's own start headings, no Dubins joins
        "start": {"point": [10, 20, -10], "bearing_deg": 90},
        "legs": [{"type": "goto", "point": [60, 20, -10]}, {"type": "goto", "point": [45, 60, -10]}]})
    r = plan_mission(m)
    assert r.found
    for leg in r.legs:
        assert leg.heading_jump_deg is not None and leg.heading_jump_deg < 1.0
    # on the path itself: the first chord points east (bearing 90); the second leg leaves along the first's last chord
    def chord(k):
        d = r.samples[k + 1] - r.samples[k]
        return math.atan2(d[1], d[0])

    assert abs(chord(0)) < math.radians(3)  # a 0.5 m chord of a turn of radius >= 8 m: within 2 deg of the tangent
    k = int(np.argmax(r.leg_index == 1))  # the first sample of the second leg
    assert abs(math.remainder(chord(k) - chord(k - 2), 2 * math.pi)) < math.radians(4)


def test_a_point_in_an_obstacle_and_a_fast_leg_are_refused_before_planning():
    base = {"name": "bad", "world": {"size": [40, 40, 20], "obstacles": [{"type": "box", "min": [15, 15, 0],
                                                                          "max": [25, 25, 20]}]},
            "start": {"point": [5, 5, 10]}}
    with pytest.raises(InputError) as e:
        plan_mission(mission_from_dict({**base, "legs": [{"type": "goto", "point": [35, 35, 10]},
                                                         {"type": "goto", "point": [20, 20, 10]}]}))
    assert e.value.field == "legs[1].point" and "inside an obstacle" in e.value.problem
    with pytest.raises(InputError) as e:
        plan_mission(mission_from_dict({**base, "legs": [{"type": "goto", "point": [35, 35, 10], "speed_m_s": 9}]}))
    assert e.value.field == "legs[0].speed_m_s"


@pytest.mark.parametrize("joins", [True, False])
def test_heading_joins_make_grid_planner_transits_leave_along_the_heading(joins):
    """Both ways a transit leaves along the heading: the mission's Dubins join, or the improved FT-A*'s own smoothing."""
    m = mission_from_dict({
        "name": "join", "world": {"size": [90, 80, 20], "origin": [0, 0, -20]}, "heading_joins": joins,
        "start": {"point": [10, 20, -10], "bearing_deg": 90},
        "legs": [{"type": "goto", "point": [60, 20, -10]}, {"type": "goto", "point": [45, 60, -10]}]})
    r = plan_mission(m)
    assert r.found
    jump = r.legs[1].heading_jump_deg
    if joins:
        assert jump < 1.0 and "start_joined_m" in r.legs[1].details
        k = int(np.argmax(r.leg_index == 1))
        d0, d1 = r.samples[k - 1] - r.samples[k - 2], r.samples[k] - r.samples[k - 1]
        turn = math.degrees(abs(math.remainder(math.atan2(d1[1], d1[0]) - math.atan2(d0[1], d0[0]), 2 * math.pi)))
        assert turn < 4.0  # chords of 0.5 m on a radius >= 8 m turn by < 4 deg
        assert r.setup.world.polyline_free(r.samples)
    else:
        assert jump < 1.0  # the improved FT-A*'s smoothing starts on the problem's start heading itself


def test_estimates_in_a_current_come_from_the_piecewise_evaluator(tmp_path):
    import yaml

    sc = {"name": "flow", "world": {"size": [80, 40, 20]}, "start": [5, 20, 10], "goal": [75, 20, 10],
          "currents": {"type": "uniform", "velocity": [0.5, 0.0, 0.0]}}
    (tmp_path / "flow.yaml").write_text(yaml.safe_dump(sc))
    legs = [{"type": "goto", "point": [75, 20, 10], "speed_m_s": 1.0}, {"type": "goto", "point": [5, 20, 10],
                                                                         "speed_m_s": 1.0}]
    r = plan_mission(mission_from_dict({"name": "f", "scenario": "flow.yaml", "start": {"point": [5, 20, 10]},
                                        "legs": legs}, str(tmp_path / "m.yaml")))
    down, up = r.legs
    # with the current: ground speed 1.5 m/s; against it: 0.5 m/s (a straight transit in open water)
    assert down.time_s == pytest.approx(down.length_m / 1.5, rel=0.02)
    assert up.time_s == pytest.approx(up.length_m / 0.5, rel=0.02)
    power = float(r.setup.vehicle.power_w(1.0))
    assert up.energy_j == pytest.approx(power * up.time_s, rel=1e-6)
    assert r.t_s[-1] == pytest.approx(down.time_s + up.time_s)


def test_a_goto_leg_into_a_goal_region_ends_on_its_nearest_boundary():
    m = mission_from_dict({
        "name": "region", "world": {"size": [80, 40, 20]}, "planner": "astar",
        "start": {"point": [5, 20, 10]},
        "legs": [{"type": "goto", "region": {"type": "box", "min": [50, 10, 5], "max": [70, 30, 15]}},
                 {"type": "goto", "point": [75, 20, 10]}]})
    r = plan_mission(m)
    assert r.found
    end = r.samples[int(np.argmax(r.leg_index == 1)) - 1]  # the last sample of the region leg
    # A* on an empty grid ends on the region's face nearest the start: x within one voxel of 50
    assert 50.0 <= end[0] <= 51.0 and 10 <= end[1] <= 30 and 5 <= end[2] <= 15
    with pytest.raises(InputError) as e:
        mission_from_dict({**m.model_dump(exclude_none=True), "legs": [
            {"type": "goto", "point": [60, 20, 10], "region": {"type": "sphere", "centre": [60, 20, 10], "radius": 3}}]})
    assert "legs" in e.value.field
