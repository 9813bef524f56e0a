"""Bad mission input: exit 2, one line naming the field, no traceback, no half-written file (issue #17)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from contract import assert_contract, run_cli

LAT0, LON0 = 42.0, -70.0
#: about 1 m north / east in degrees at LAT0
DLAT, DLON = 1 / 111_000, 1 / 82_600


def ll(x, y, depth=None):
    p = [LAT0 + y * DLAT, LON0 + x * DLON]
    return p if depth is None else [*p, depth]


@pytest.fixture(scope="module")
def harbour(tmp_path_factory):
    """A 60 x 50 m seabed 20 m deep with land east of x = 48 m, and a datum."""
    d = tmp_path_factory.mktemp("harbour")
    z = np.full((50, 60), -20.0)  # rows y, columns x
    z[:, 48:] = 3.0
    np.save(d / "seabed.npy", z)
    sc = {"name": "harbour", "datum": {"lat": LAT0, "lon": LON0},
          "world": {"terrain": {"source": "seabed.npy", "cell_size_m": 1.0, "min_altitude_m": 2.0}, "resolution": 1.0},
          "start": [5, 5, -8], "goal": [10, 10, -8]}
    (d / "harbour.yaml").write_text(yaml.safe_dump(sc))
    (d / "point.geojson").write_text(json.dumps({"type": "Point", "coordinates": [LON0, LAT0]}))
    (d / "bad.json").write_text("{not json")
    return d


def _mission(d, name, legs, **extra):
    m = {"name": "bad", "scenario": "harbour.yaml", "start": {"latlon": ll(5, 5, 8)}, "legs": legs, **extra}
    p = d / f"{name}.yaml"
    p.write_text(yaml.safe_dump(m))
    return p


SURVEY = {"type": "survey", "depth_m": 8, "line_spacing_m": 8}
CASES = [
    ("self-intersecting survey polygon", [{**SURVEY, "polygon_latlon": [ll(10, 10), ll(30, 30), ll(30, 10), ll(10, 30)]}],
     {}, "legs[0].polygon_latlon", "self-intersects"),
    ("self-intersecting no-go polygon", [{"type": "goto", "latlon": ll(20, 20, 8)}],
     {"no_go": [{"type": "polygon", "latlon": [ll(10, 10), ll(30, 30), ll(30, 10), ll(10, 30)]}]}, "no_go[0].latlon",
     "self-intersects"),
    ("survey polygon outside the terrain", [{**SURVEY, "polygon_latlon": [ll(10, 10), ll(90, 10), ll(90, 40), ll(10, 40)]}],
     {}, "legs[0].polygon_latlon", "outside the terrain"),
    ("leg point on land", [{"type": "goto", "latlon": ll(55, 20, 5)}], {}, "legs[0].latlon", "on land"),
    ("leg point under the seabed", [{"type": "goto", "latlon": ll(20, 20, 25)}], {}, "legs[0].latlon", "under the seabed"),
    ("unknown leg type", [{"type": "teleport", "latlon": ll(20, 20, 8)}], {}, "legs[0]", "unknown leg type"),
    ("missing GeoJSON file", [{"type": "goto", "latlon": ll(20, 20, 8)}],
     {"no_go": [{"type": "polygon", "geojson": "nowhere.geojson"}]}, "no_go[0].geojson", "no such GeoJSON"),
    ("GeoJSON not a polygon", [{"type": "goto", "latlon": ll(20, 20, 8)}],
     {"no_go": [{"type": "polygon", "geojson": "point.geojson"}]}, "no_go[0].geojson", "no Polygon"),
    ("GeoJSON not JSON", [{"type": "goto", "latlon": ll(20, 20, 8)}],
     {"no_go": [{"type": "polygon", "geojson": "bad.json"}]}, "no_go[0].geojson", "not GeoJSON"),
    ("altitude survey without a seabed is fine here; a zero spacing is not",
     [{**SURVEY, "line_spacing_m": 0, "polygon_latlon": [ll(10, 10), ll(30, 10), ll(30, 30)]}], {},
     "legs[0].line_spacing_m", "greater than 0"),
]


@pytest.mark.parametrize("case, legs, extra, field, text", CASES, ids=[c[0] for c in CASES])
def test_bad_mission_exits_2_naming_the_field(harbour, case, legs, extra, field, text):
    out = harbour / "out"
    p = _mission(harbour, case.replace(" ", "-"), legs, **extra)
    proc = run_cli(["mission", str(p), "--out", str(out), "--quiet"])
    msg = assert_contract(proc, 2, names=field, out_dir=harbour)
    assert text in msg
    assert not (out / "mission.json").exists()


def test_unknown_export_extension_exits_2_before_planning(harbour):
    p = _mission(harbour, "export", [{"type": "goto", "latlon": ll(20, 20, 8)}])
    msg = assert_contract(run_cli(["mission", str(p), "--export", str(harbour / "m.shp")]), 2, names="--export")
    assert ".gpx" in msg


def test_missing_mission_file_exits_2(harbour):
    assert_contract(run_cli(["mission", str(harbour / "none.yaml")]), 2, names="mission")
