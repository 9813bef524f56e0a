"""The one frame convention (ftastar.world.frames): ENU <-> lat/lon/depth, compass bearings, frame_of.

The oracles are pyproj itself, set up here from the documented definition (an
azimuthal-equidistant projection centred on the datum, docs/frames.md), and
pyproj.Geod for distances and azimuths on the ellipsoid.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from pyproj import Geod, Transformer

from ftastar.errors import InputError
from ftastar.world.frames import LocalFrame, aeqd_frame, frame_of
from ftastar.world.scenario import scenario_from_dict

GEOD = Geod(ellps="WGS84")
LAT0, LON0 = 43.1, 5.9


@pytest.fixture(scope="module")
def frame() -> LocalFrame:
    return aeqd_frame(LAT0, LON0, surface_z_m=20.0)


def _points(n=200, seed=3):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-5000, 5000, n), rng.uniform(-5000, 5000, n), rng.uniform(-100, 20, n)])


def test_round_trip_to_a_micrometre(frame):
    P = _points()
    lat, lon, depth = frame.to_latlon(P)
    np.testing.assert_allclose(depth, 20.0 - P[:, 2])
    Q = frame.from_latlon(lat, lon, depth)
    assert np.abs(Q - P).max() < 1e-6


def test_latlon_against_pyproj_and_the_geodesic(frame):
    # 1000 m east / north of the datum is 1000 m away on the ellipsoid, due east / north
    lat, lon, _ = frame.to_latlon(np.array([[1000.0, 0.0, 0.0], [0.0, 1000.0, 0.0], [0.0, 0.0, 0.0]]))
    az, _, dist = GEOD.inv([LON0, LON0], [LAT0, LAT0], lon[:2], lat[:2])
    np.testing.assert_allclose(dist, 1000.0, atol=1e-6)
    np.testing.assert_allclose(az, [90.0, 0.0], atol=1e-9)
    assert (lat[2], lon[2]) == pytest.approx((LAT0, LON0), abs=1e-12)
    assert frame.origin_latlon == pytest.approx((LAT0, LON0), abs=1e-12)
    # any point: the documented AEQD, set up independently
    inv = Transformer.from_crs(f"+proj=aeqd +lat_0={LAT0} +lon_0={LON0} +datum=WGS84 +units=m", "EPSG:4326",
                               always_xy=True)
    P = _points()
    lo, la = inv.transform(P[:, 0], P[:, 1])
    lat, lon, _ = frame.to_latlon(P)
    np.testing.assert_allclose(lat, la, atol=1e-10)
    np.testing.assert_allclose(lon, lo, atol=1e-10)
    # one point in, scalars out
    one = frame.to_latlon(P[0])
    assert np.ndim(one[0]) == 0 and one[0] == pytest.approx(lat[0])
    assert frame.from_latlon(one[0], one[1], one[2]) == pytest.approx(P[0], abs=1e-6)


def test_compass_bearings_grid_and_true(frame):
    h = np.radians([0.0, 90.0, 180.0, -90.0, 45.0, 400.0])
    np.testing.assert_allclose(frame.compass_bearing_deg(h), [90.0, 0.0, 270.0, 180.0, 45.0, 50.0], atol=1e-9)
    b = np.array([0.0, 90.0, 180.0, 270.0, 359.0])
    back = frame.heading_from_bearing_rad(b)
    assert np.all(back > -math.pi) and np.all(back <= math.pi)
    np.testing.assert_allclose(frame.compass_bearing_deg(back), b, atol=1e-9)
    # true bearing: a short step along the heading, measured on the ellipsoid
    P = _points(50)
    h = np.random.default_rng(4).uniform(-math.pi, math.pi, len(P))
    step = P[:, :2] + 0.01 * np.column_stack([np.cos(h), np.sin(h)])
    la0, lo0, _ = frame.to_latlon(np.column_stack([P[:, :2], np.zeros(len(P))]))
    la1, lo1, _ = frame.to_latlon(np.column_stack([step, np.zeros(len(P))]))
    az, _, _ = GEOD.inv(lo0, la0, lo1, la1)
    got = frame.compass_bearing_deg(h, P[:, :2])
    diff = (got - np.mod(az, 360.0) + 180.0) % 360.0 - 180.0
    assert np.abs(diff).max() < 1e-3
    # 5 km east of the central meridian at 43 N the convergence is about d/R tan(lat) ~ 0.04 deg, not 0
    conv = frame.grid_convergence_deg([[5000.0, 0.0]])[0]
    assert conv == pytest.approx(math.degrees(5000.0 / 6.371e6 * math.tan(math.radians(LAT0))), rel=0.02)
    np.testing.assert_allclose(frame.heading_from_bearing_rad(got, P[:, :2]), np.arctan2(np.sin(h), np.cos(h)),
                               atol=1e-9)


def _scenario(**kw):
    d = {"name": "f", "world": {"size": [40, 30, 20]}, "start": [2, 2, 10], "goal": [30, 20, 10]}
    d.update(kw)
    return scenario_from_dict(d)


def test_frame_of_a_datum_scenario_and_none_without():
    from ftastar.pipeline import prepare

    setup = prepare(_scenario(datum={"lat": LAT0, "lon": LON0}))
    f = frame_of(setup)
    assert f is not None and f.source == "datum" and f.surface_z_m == 20.0  # the world's top face
    assert f.origin_latlon == pytest.approx((LAT0, LON0), abs=1e-12)
    assert frame_of(setup.world, setup.scenario).describe() == f.describe()
    g = frame_of(prepare(_scenario(datum={"lat": LAT0, "lon": LON0, "surface_z_m": 0.0})))
    assert g is not None and g.to_latlon([0.0, 0.0, -7.0])[2] == pytest.approx(7.0)
    assert frame_of(prepare(_scenario())) is None


def test_datum_is_validated_and_unset_datum_keeps_hashes():
    with pytest.raises(InputError, match=r"datum\.lat"):
        _scenario(datum={"lat": 95.0, "lon": 0.0})
    with pytest.raises(InputError, match=r"datum\.height"):
        _scenario(datum={"lat": 1.0, "lon": 0.0, "height": 3})
    sc = _scenario()
    assert "datum" not in sc.model_dump(mode="json")  # dumps (and content hashes) of older files unchanged


def test_frame_of_a_terrain_is_its_projection():
    from ftastar.world.scenario import TerrainSpec
    from ftastar.world.terrain import load_bathymetry

    bathy = load_bathymetry(TerrainSpec(source="topobathy", region=(-124.6, -124.0, 48.2, 48.5)), (2000.0, 2000.0))
    world = SimpleNamespace(terrain=SimpleNamespace(bathy=bathy))
    f = frame_of(world, _scenario())
    assert f is not None and f.source == "terrain" and f.surface_z_m == 0.0
    x, y = bathy.x_m[[0, 3, -1]], bathy.y_m[[0, 2, -1]]
    lat, lon, depth = f.to_latlon(np.column_stack([x, y, [-10.0, -20.0, -30.0]]))
    la, lo = bathy.to_latlon(x, y)
    np.testing.assert_allclose(lat, la, atol=1e-12)
    np.testing.assert_allclose(lon, lo, atol=1e-12)
    np.testing.assert_allclose(depth, [10.0, 20.0, 30.0])
    with pytest.raises(InputError, match="datum"):
        frame_of(world, _scenario(datum={"lat": LAT0, "lon": LON0}))


def test_start_and_goal_latlon_in_a_datum_world_go_through_the_frame():
    from ftastar.pipeline import prepare
    from ftastar.world.frames import frame_of
    from ftastar.world.scenario import scenario_from_dict

    d = {"name": "ll", "world": {"size": [200, 120, 40]}, "datum": {"lat": 48.2, "lon": -123.5},
         "start_latlon": [48.2005, -123.4990, 10.0], "goal_latlon": [48.2004, -123.4980, 25.0]}
    setup = prepare(scenario_from_dict(d))
    frame = frame_of(setup)
    for which, ll in (("start", d["start_latlon"]), ("goal", d["goal_latlon"])):
        p = getattr(setup.problem, which + "_m")
        back = frame.to_latlon(p)
        # the endpoint check snaps to the voxel centre: within half a voxel diagonal of the asked position
        assert np.linalg.norm(p - frame.from_latlon(*ll)) <= 0.87
        assert abs(float(back[2]) - ll[2]) <= 0.5
    with pytest.raises(InputError) as e:
        prepare(scenario_from_dict({k: v for k, v in d.items() if k != "datum"}))
    assert e.value.field == "start_latlon"
