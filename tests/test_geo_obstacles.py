"""Geographic obstacles: polygon prisms (inline, GeoJSON, holes), circles and hazards, against shapely and pyproj."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from pyproj import Transformer

from ftastar.errors import InputError
from ftastar.world.geo_obstacles import PolygonPrism, polygon_signed_distance, read_geojson_polygons
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.world import build_world

LAT0, LON0 = 42.0, -70.0
#: the local frame of a datum at (LAT0, LON0), built here independently of ftastar's frame code
TO_LOCAL = Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={LAT0} +lon_0={LON0} +datum=WGS84 +units=m",
                                always_xy=True)
TO_LL = Transformer.from_crs(f"+proj=aeqd +lat_0={LAT0} +lon_0={LON0} +datum=WGS84 +units=m", "EPSG:4326",
                             always_xy=True)


def _latlon(x, y):
    lon, lat = TO_LL.transform(x, y)
    return [float(lat), float(lon)]


def _oracle(poly, P):
    pts = shapely.points(P)
    d = shapely.distance(poly.boundary, pts)
    return np.where(shapely.contains(poly, pts), -d, d)


def test_polygon_signed_distance_matches_shapely_with_holes_and_concavity():
    ext = [(0, 0), (40, 0), (40, 30), (22, 12), (20, 45), (0, 30)]  # concave
    hole = [(5, 5), (15, 5), (10, 15)]
    other = [(50, 50), (60, 50), (55, 58)]  # a second polygon (a MultiPolygon)
    poly = shapely.MultiPolygon([shapely.Polygon(ext, [hole]), shapely.Polygon(other)])
    rng = np.random.default_rng(7)
    P = rng.uniform(-10, 70, (4000, 2))
    d = polygon_signed_distance([np.array(ext), np.array(hole), np.array(other)], P[:, 0], P[:, 1])
    np.testing.assert_allclose(d, _oracle(poly, P), atol=1e-9)


def test_prism_signed_distance_combines_footprint_and_depth_band():
    ring = np.array([(0, 0), (30, 0), (30, 20), (0, 20)], float)
    pr = PolygonPrism((ring,), -15.0, -5.0)
    poly = shapely.Polygon(ring)
    rng = np.random.default_rng(3)
    P = rng.uniform([-10, -10, -30], [40, 30, 10], (3000, 3))
    d2 = _oracle(poly, P[:, :2])
    dz = np.maximum(-15.0 - P[:, 2], P[:, 2] + 5.0)
    # outside both: the Euclidean distance to the prism's rim; inside: the nearer face
    expect = np.where((d2 <= 0) & (dz <= 0), np.maximum(d2, dz),
                      np.hypot(np.maximum(d2, 0), np.maximum(dz, 0)))
    np.testing.assert_allclose(pr.signed_distance(P[:, 0], P[:, 1], P[:, 2]), expect, atol=1e-9)
    # broadcast axes, as the block store and the safety field evaluate it
    xs, ys, zs = np.arange(0, 30.0, 7)[:, None, None], np.arange(0, 20.0, 6)[None, :, None], np.array([-10.0])[None, None]
    assert pr.signed_distance(xs, ys, zs).shape == (5, 4, 1)
    assert pr.volume_m3() == pytest.approx(600.0 * 10.0)
    V, T = pr.mesh()
    assert V.shape[1] == 3 and T.max() < len(V)


@pytest.fixture(scope="module")
def geo_world(tmp_path_factory):
    d = tmp_path_factory.mktemp("geo")
    outer = [[20, 10], [50, 10], [50, 40], [20, 40]]
    hole = [[30, 20], [40, 20], [40, 30], [30, 30]]
    ring = [TO_LL.transform(x, y) for x, y in outer]  # lon, lat (RFC 7946)
    hole_ll = [TO_LL.transform(x, y) for x, y in hole]
    feats = [
        {"type": "Feature", "properties": {"kind": "nogo"},
         "geometry": {"type": "MultiPolygon", "coordinates": [[[*ring, ring[0]], [*hole_ll, hole_ll[0]]]]}},
        {"type": "Feature", "properties": {"kind": "ignored"},
         "geometry": {"type": "Polygon", "coordinates": [[list(TO_LL.transform(x, y)) for x, y in
                                                          [(2, 50), (10, 50), (10, 58), (2, 50)]]]}},
    ]
    (d / "zones.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    sc = scenario_from_dict({
        "name": "geo", "datum": {"lat": LAT0, "lon": LON0, "surface_z_m": 0.0},
        "world": {"size": [64, 64, 30], "origin": [0, 0, -30], "obstacles": [
            {"type": "polygon", "geojson": "zones.geojson", "where": {"kind": "nogo"}, "depth": [5, 20]},
            {"type": "circle", "centre_latlon": _latlon(10, 10), "radius": 4.0},
            {"type": "hazard", "latlon": [*_latlon(55, 55), 12.0], "radius": 3.0},
        ]},
        "start": [2, 2, -10], "goal": [60, 60, -10]}, str(d / "s.yaml"))
    return sc, build_world(sc.world, base_dir=str(d), scenario=sc, storage="sparse")


def test_geojson_prism_is_placed_by_the_frame_with_its_hole(geo_world):
    _, w = geo_world
    prism, circle, hazard = w.obstacles
    assert (prism.kind, circle.kind, hazard.kind) == ("polygon", "circle", "hazard")
    P = np.array([[25, 15, -10], [35, 25, -10], [25, 15, -2], [25, 15, -25], [5, 55, -10],  # prism, hole, above, below, filtered
                  [10, 10, -28], [14.5, 10, -10], [55, 55, -12], [55, 55, -16]])
    inside = [ob.signed_distance(P[:, 0], P[:, 1], P[:, 2]) < 0 for ob in (prism, circle, hazard)]
    np.testing.assert_array_equal(inside[0], [1, 0, 0, 0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(inside[1], [0, 0, 0, 0, 0, 1, 0, 0, 0])  # whole water column; 4.5 m off the centre
    np.testing.assert_array_equal(inside[2], [0, 0, 0, 0, 0, 0, 0, 1, 0])
    # the vertices land where pyproj's own AEQD puts them (to a millimetre)
    lo, hi = prism.aabb()
    np.testing.assert_allclose([lo[0], lo[1], hi[0], hi[1]], [20, 10, 50, 40], atol=1e-3)
    np.testing.assert_allclose([lo[2], hi[2]], [-20, -5])
    assert not w.is_free(np.array([[25.0, 15.0, -10.0]]))[0]
    assert w.is_free(np.array([[35.0, 25.0, -12.0]]))[0]  # the hole is water (5 m from every wall)


def test_sparse_and_dense_worlds_agree_with_geographic_obstacles(geo_world):
    sc, w = geo_world
    dense = build_world(sc.world, base_dir=str(__import__("pathlib").Path(sc.source_path).parent), scenario=sc,
                        storage="dense")
    np.testing.assert_array_equal(w.blocked, dense.blocked)
    assert dense.blocked.any()


def test_self_intersecting_polygon_is_refused_naming_the_field():
    with pytest.raises(InputError) as e:
        scenario_from_dict({"name": "x", "world": {"size": [10, 10, 10], "obstacles": [
            {"type": "polygon", "latlon": [[42, -70], [42.001, -69.999], [42, -69.999], [42.001, -70]]}]},
            "start": [1, 1, 1], "goal": [2, 2, 2]})
    assert e.value.field == "world.obstacles[0].latlon" and "self-intersects" in e.value.problem


def test_latlon_without_a_frame_is_refused():
    sc = scenario_from_dict({"name": "x", "world": {"size": [10, 10, 10], "obstacles": [
        {"type": "circle", "centre_latlon": [42, -70], "radius": 2}]}, "start": [1, 1, 1], "goal": [2, 2, 2]})
    with pytest.raises(InputError) as e:
        build_world(sc.world, scenario=sc)
    assert e.value.field == "world.obstacles[0].centre_latlon" and "datum" in e.value.problem


@pytest.mark.parametrize("doc, what", [
    ({"type": "Point", "coordinates": [-70, 42]}, "no Polygon or MultiPolygon"),
    ({"type": "Polygon", "coordinates": [[[-70, 42], [-69.99, 42.01], [-69.99, 42], [-70, 42.01], [-70, 42]]]},
     "not a valid polygon"),
    ({"type": "Polygon", "coordinates": [[[42, -70], [42.01, 95], [42, 95.1], [42, -70]]]}, "RFC 7946"),
])
def test_geojson_that_is_not_a_usable_polygon_is_refused(tmp_path, doc, what):
    p = tmp_path / "z.geojson"
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError) as e:
        read_geojson_polygons(p, None, "no_go[0].geojson")
    assert e.value.field == "no_go[0].geojson" and what in e.value.problem
