"""Every export read back with an independent parser, positions within 0.1 m of the plan.

Lat/lon are converted back to local metres with pyproj set up here from the
documented frame (AEQD centred on the datum, depth = surface_z_m - z; docs/frames.md),
never with ftastar's frame code.  Parsers: csv, json (GeoJSON, QGC), lxml (KML),
gpxpy (GPX), pyyaml (ROS), a ten-line reader of the MOOS ``points =`` line.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from pyproj import Transformer

from ftastar.errors import InputError
from ftastar.export import EXPORT_FORMATS, ExportTrack, track_of_flight, track_of_plan, write_exports
from ftastar.world.scenario import scenario_from_dict

LAT0, LON0, TOP = 43.1, 5.9, 20.0
TOL_M = 0.1
SCENARIO = {"name": "exp", "world": {"size": [50, 30, TOP], "resolution": 1.0,
                                     "obstacles": [{"type": "sphere", "center": [25, 15, 10], "radius": 6}]},
            "start": [4, 4, 10], "goal": [46, 26, 12], "planner": {"name": "astar"}}


def _to_local(lat, lon, depth) -> np.ndarray:
    fwd = Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={LAT0} +lon_0={LON0} +datum=WGS84 +units=m",
                               always_xy=True)
    x, y = fwd.transform(np.asarray(lon, float), np.asarray(lat, float))
    return np.column_stack([x, y, TOP - np.asarray(depth, float)])


@pytest.fixture(scope="module")
def planned():
    from ftastar.pipeline import prepare, run
    from ftastar.vehicle.report import fly_plan

    setup = prepare(scenario_from_dict({**SCENARIO, "datum": {"lat": LAT0, "lon": LON0}}))
    result, _ = run(setup)
    assert result.found
    flight = fly_plan(setup, result, 3.0)
    return setup, result, flight


@pytest.fixture(scope="module")
def files(planned, tmp_path_factory):
    setup, result, _ = planned
    d = tmp_path_factory.mktemp("exp")
    track = track_of_plan(setup, result)
    paths = [str(d / f"p{ext}") for ext in EXPORT_FORMATS]
    assert write_exports(paths, track) == paths
    return {ext: d / f"p{ext}" for ext in EXPORT_FORMATS}, track, result


def _close(got: np.ndarray, want: np.ndarray) -> None:
    assert got.shape == want.shape
    assert np.abs(got - want).max() < TOL_M


def test_track_of_plan_is_every_sample_timed_at_the_planned_speed(files, planned):
    setup, result, _ = planned
    _, track, _ = files
    S = result.samples
    assert len(track) == len(S) and np.array_equal(track.xyz, S)
    speed = result.stats.get("planned_speed_m_s", setup.limits.cruise_speed_m_s)
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(S, axis=0), axis=1))])
    np.testing.assert_allclose(track.t_s, arc / speed)
    # the flagged samples are the planner's waypoints (which lie on the samples)
    np.testing.assert_allclose(track.xyz[track.waypoint], result.waypoints, atol=1e-9)


def test_csv(files):
    f, _, result = files
    rows = list(csv.DictReader(f[".csv"].open()))
    lat, lon, depth = (np.array([float(r[k]) for r in rows]) for k in ("lat", "lon", "depth_m"))
    _close(_to_local(lat, lon, depth), result.samples)
    xyz = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    _close(xyz, result.samples)
    wp = np.array([r["waypoint"] == "1" for r in rows])
    _close(xyz[wp], result.waypoints)
    # heading as a compass bearing: the first segment's direction, clockwise from north
    d = result.samples[1] - result.samples[0]
    assert float(rows[0]["heading_bearing_deg"]) == pytest.approx(math.degrees(math.atan2(d[0], d[1])) % 360, abs=0.05)


def test_geojson_rfc7946(files):
    f, _, result = files
    g = json.loads(f[".geojson"].read_text())
    assert g["type"] == "FeatureCollection" and "crs" not in g
    lines = [ft for ft in g["features"] if ft["geometry"]["type"] == "LineString"]
    points = [ft for ft in g["features"] if ft["geometry"]["type"] == "Point"]
    assert len(lines) == 1 and len(points) == len(result.waypoints)
    C = np.array(lines[0]["geometry"]["coordinates"])  # [lon, lat, altitude]
    assert np.all(np.abs(C[:, 0] - LON0) < 0.01) and np.all(np.abs(C[:, 1] - LAT0) < 0.01)  # lon first
    np.testing.assert_allclose(C[:, 2], -np.array(lines[0]["properties"]["depth_m"]))
    _close(_to_local(C[:, 1], C[:, 0], -C[:, 2]), result.samples)
    P = np.array([p["geometry"]["coordinates"] for p in points])
    _close(_to_local(P[:, 1], P[:, 0], [p["properties"]["depth_m"] for p in points]), result.waypoints)


def test_kml(files):
    from lxml import etree

    f, _, result = files
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = etree.parse(str(f[".kml"]))
    folders = root.findall(".//k:Folder", ns)
    assert len(folders) == 1
    ls = folders[0].find(".//k:LineString", ns)
    assert ls.findtext("k:altitudeMode", namespaces=ns) == "absolute"
    C = np.array([[float(v) for v in t.split(",")] for t in ls.findtext("k:coordinates", namespaces=ns).split()])
    _close(_to_local(C[:, 1], C[:, 0], -C[:, 2]), result.samples)
    assert C[:, 2].max() < 0  # below the sea surface: negative altitude
    pts = folders[0].findall(".//k:Point/k:coordinates", ns)
    P = np.array([[float(v) for v in p.text.split(",")] for p in pts])
    _close(_to_local(P[:, 1], P[:, 0], -P[:, 2]), result.waypoints)


def test_gpx(files):
    import gpxpy

    f, _, result = files
    gpx = gpxpy.parse(f[".gpx"].read_text())
    assert len(gpx.routes) == 1 and len(gpx.tracks) == 1 and len(gpx.tracks[0].segments) == 1
    T = gpx.tracks[0].segments[0].points
    _close(_to_local([p.latitude for p in T], [p.longitude for p in T], [-p.elevation for p in T]), result.samples)
    R = gpx.routes[0].points
    _close(_to_local([p.latitude for p in R], [p.longitude for p in R], [-p.elevation for p in R]), result.waypoints)


def test_qgc_plan(files):
    f, track, result = files
    plan = json.loads(f[".plan"].read_text())
    assert plan["fileType"] == "Plan" and plan["mission"]["vehicleType"] == 12  # MAV_TYPE_SUBMARINE
    wps = [it for it in plan["mission"]["items"] if it["command"] == 16]  # MAV_CMD_NAV_WAYPOINT
    assert all(it["frame"] == 3 for it in wps)  # MAV_FRAME_GLOBAL_RELATIVE_ALT, home on the surface
    A = np.array([it["params"][4:7] for it in wps])
    np.testing.assert_allclose(A[:, 2], [it["Altitude"] for it in wps])
    _close(_to_local(A[:, 0], A[:, 1], -A[:, 2]), result.samples)
    speed = [it["params"][1] for it in plan["mission"]["items"] if it["command"] == 178]
    assert speed == [pytest.approx(track.speed_m_s[0], abs=1e-3)]
    assert [it["doJumpId"] for it in plan["mission"]["items"]] == list(range(1, len(plan["mission"]["items"]) + 1))


def _moos_points(text: str) -> list[np.ndarray]:
    legs = []
    for line in text.splitlines():
        key, _, value = line.partition("=")
        if key.strip() == "points":
            legs.append(np.array([[float(v) for v in p.split(",")] for p in value.strip().split(":")]))
    return legs


def test_moos_behaviour(files):
    f, _, result = files
    text = f[".bhv"].read_text()
    assert "Behavior = BHV_Waypoint" in text and f"LatOrigin = {LAT0:.9f}" in text
    legs = _moos_points(text)
    assert len(legs) == 1
    _close(legs[0], result.samples[:, :2])


def test_ros_path(files):
    from scipy.spatial.transform import Rotation

    f, track, result = files
    msg = yaml.safe_load(f[".yaml"].read_text())
    assert set(msg) == {"header", "poses"} and msg["header"]["frame_id"] == "map"
    P = np.array([[p["pose"]["position"][k] for k in "xyz"] for p in msg["poses"]])
    _close(P, result.samples)
    q = np.array([[p["pose"]["orientation"][k] for k in "xyzw"] for p in msg["poses"]])
    fwd = Rotation.from_quat(q).apply([1.0, 0.0, 0.0])  # the body x axis, in ENU
    h, th = track.heading_rad, track.pitch_rad
    np.testing.assert_allclose(fwd, np.column_stack([np.cos(th) * np.cos(h), np.cos(th) * np.sin(h), np.sin(th)]),
                               atol=1e-6)
    t = np.array([p["header"]["stamp"]["sec"] + 1e-9 * p["header"]["stamp"]["nanosec"] for p in msg["poses"]])
    np.testing.assert_allclose(t, track.t_s, atol=1e-6)


def test_flight_track_exports(planned, tmp_path):
    import gpxpy

    setup, result, flight = planned
    tr = track_of_flight(setup, result, flight)
    assert tr.kind == "flight" and len(tr) == len(flight.t)
    np.testing.assert_allclose(tr.speed_m_s, np.linalg.norm(flight.ground_velocity, axis=1))
    out = write_exports([str(tmp_path / "f.gpx"), str(tmp_path / "f.csv")], tr)
    T = gpxpy.parse(Path(out[0]).read_text()).tracks[0].segments[0].points
    _close(_to_local([p.latitude for p in T], [p.longitude for p in T], [-p.elevation for p in T]), flight.position)
    rows = list(csv.DictReader(Path(out[1]).read_text().splitlines()))
    np.testing.assert_allclose([float(r["t_s"]) for r in rows], flight.t, atol=1e-3)


def _two_legs(frame) -> ExportTrack:
    xyz = np.array([[0, 0, 10], [10, 0, 10], [10, 10, 8], [20, 10, 8], [20, 20, 8.0]])
    n = len(xyz)
    return ExportTrack(xyz, np.arange(n, dtype=float), np.ones(n), np.zeros(n), np.zeros(n), [0, 0, 1, 1, 1],
                       [True, False, True, False, True], ["transit, 1", "survey"], "two legs & <more>", frame)


def test_multi_leg_track_folders_segments_behaviours(tmp_path):
    import gpxpy
    from lxml import etree

    from ftastar.world.frames import aeqd_frame

    tr = _two_legs(aeqd_frame(LAT0, LON0, TOP))
    paths = write_exports([str(tmp_path / f"m{e}") for e in (".kml", ".gpx", ".bhv", ".geojson")], tr)
    kml = etree.parse(paths[0])
    names = [f.findtext("{http://www.opengis.net/kml/2.2}name") for f in kml.iter("{http://www.opengis.net/kml/2.2}Folder")]
    assert names == ["transit, 1", "survey"]
    assert kml.findtext("{http://www.opengis.net/kml/2.2}Document/{http://www.opengis.net/kml/2.2}name") == \
        "two legs & <more>"
    gpx = gpxpy.parse(Path(paths[1]).read_text())
    segs = gpx.tracks[0].segments
    assert gpx.name == "two legs & <more>" and [p.name for p in gpx.routes[0].points] == ["WP0", "WP1", "WP2"]
    assert [len(s.points) for s in segs] == [2, 3]
    legs = _moos_points(Path(paths[2]).read_text())
    _close(legs[1], tr.xyz[2:, :2])
    g = json.loads(Path(paths[3]).read_text())
    assert [ft["properties"]["leg_name"] for ft in g["features"] if ft["geometry"]["type"] == "LineString"] == \
        ["transit, 1", "survey"]


def test_without_a_frame_local_formats_work_and_latlon_ones_refuse(tmp_path):
    tr = _two_legs(None)
    out = write_exports([str(tmp_path / "l.csv"), str(tmp_path / "l.bhv"), str(tmp_path / "l.yml")], tr)
    rows = list(csv.DictReader(Path(out[0]).read_text().splitlines()))
    assert rows[0]["lat"] == "" and float(rows[3]["x_m"]) == 20.0
    assert [r["leg_name"] for r in rows] == ["transit, 1"] * 2 + ["survey"] * 3
    assert "no geographic datum" in Path(out[1]).read_text()
    assert len(yaml.safe_load(Path(out[2]).read_text())["poses"]) == 5
    for ext in (".gpx", ".kml", ".geojson", ".plan"):
        with pytest.raises(InputError, match=r"--export.*datum"):
            write_exports([str(tmp_path / "ok.csv"), str(tmp_path / f"l{ext}")], tr)
    assert not (tmp_path / "ok.csv").exists()  # refused before anything was written


def test_docs_name_every_format_and_the_csv_columns():
    from ftastar.export.csvgeo import CSV_COLUMNS

    doc = (Path(__file__).resolve().parents[1] / "docs" / "exports.md").read_text()
    assert all(f"| `{ext}`" in doc for ext in EXPORT_FORMATS)
    assert ",".join(CSV_COLUMNS) in doc  # the CSV example's header row is the current one


def test_trajectory_csv_carries_bearing_latlon_depth_in_a_geographic_frame(planned, tmp_path):
    """trajectory.csv with the world's frame: lat/lon/depth round-trip through an independent AEQD set-up,
    and the bearing column is the geodesic azimuth of the ground track where the vehicle flies straight."""
    import csv

    from pyproj import Geod

    from ftastar.vehicle.report import FRAME_COLUMNS, TRAJECTORY_COLUMNS, write_trajectory_csv
    from ftastar.world.frames import frame_of

    setup, _result, flight = planned
    out = write_trajectory_csv(flight, tmp_path / "trajectory.csv", frame=frame_of(setup))
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == TRAJECTORY_COLUMNS + FRAME_COLUMNS
    data = np.array(rows[1:], dtype=float)
    col = {c: i for i, c in enumerate(rows[0])}
    local = _to_local(data[:, col["lat_deg"]], data[:, col["lon_deg"]], data[:, col["depth_m"]])
    assert np.abs(local - data[:, 1:4]).max() < TOL_M
    # the bearing is the geodesic azimuth from each sample to the point 1 m ahead along its heading
    inv = Transformer.from_crs(f"+proj=aeqd +lat_0={LAT0} +lon_0={LON0} +datum=WGS84 +units=m", "EPSG:4326",
                               always_xy=True)
    psi = flight.eta[:, 3]
    lon1, lat1 = inv.transform(flight.eta[:, 0] + np.cos(psi), flight.eta[:, 1] + np.sin(psi))
    az, _, _ = Geod(ellps="WGS84").inv(data[:, col["lon_deg"]], data[:, col["lat_deg"]], lon1, lat1)
    diff = (data[:, col["heading_bearing_deg"]] - np.mod(az, 360.0) + 180.0) % 360.0 - 180.0
    assert np.abs(diff).max() < 0.01
    # without a frame the columns are the plain ones
    plain = write_trajectory_csv(flight, tmp_path / "plain.csv")
    with open(plain, newline="") as fh:
        assert tuple(next(csv.reader(fh))) == TRAJECTORY_COLUMNS
