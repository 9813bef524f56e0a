"""``--export`` bad input (issue #17): exit 2, one line naming ``--export``, no traceback, no half-written file.

Destinations and extensions are checked before the world is built; a lat/lon format
for a world without a geographic frame right after it is built, before any planning.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from contract import assert_contract, run_cli


def _scenario(d: Path, datum: bool) -> str:
    sc = {"name": "tiny-export", "world": {"size": [30, 20, 12], "resolution": 1.0},
          "start": [3, 3, 6], "goal": [26, 16, 6], "planner": {"name": "astar"}}
    if datum:
        sc["datum"] = {"lat": 43.1, "lon": 5.9}
    p = d / ("geo.yaml" if datum else "local.yaml")
    p.write_text(yaml.safe_dump(sc))
    return str(p)


CASES = [
    # (command, datum?, export names (relative to the out dir), what the message says)
    ("plan", True, ["path.gpz"], "unknown export format '.gpz'"),
    ("plan", True, ["path"], "no extension"),
    ("track", True, ["path.shp"], ".geojson"),
    ("plan", True, ["missing-dir/path.gpx"], "does not exist"),
    ("track", True, ["missing-dir/path.csv"], "does not exist"),
    ("plan", False, ["path.gpx"], "datum"),
    ("plan", False, ["path.csv", "path.kml"], "datum"),
    ("track", False, ["path.plan"], "datum"),
    ("plan", False, ["path.geojson"], "terrain"),
    ("plan", True, ["path.csv", "path.csv"], "given twice"),
]


@pytest.mark.parametrize(("command", "datum", "names", "says"), CASES,
                         ids=[f"{c[0]}-{'geo' if c[1] else 'local'}-{'+'.join(c[2])}" for c in CASES])
def test_bad_export_exits_2_naming_the_option(tmp_path, command, datum, names, says):
    sc = _scenario(tmp_path, datum)
    args = [command, sc, "--quiet"]
    for n in names:
        args += ["--export", str(tmp_path / n)]
    msg = assert_contract(run_cli(args), 2, "--export", tmp_path)
    assert says in msg
    # nothing was exported (no complete file either: the check comes before any work)
    assert sorted(p.name for p in tmp_path.iterdir()) == [Path(sc).name]


def test_export_to_a_directory_path_is_refused(tmp_path):
    sc = _scenario(tmp_path, True)
    (tmp_path / "d.csv").mkdir()
    msg = assert_contract(run_cli(["plan", sc, "--export", str(tmp_path / "d.csv")]), 2, "--export", tmp_path)
    assert "not a regular file" in msg


def test_datum_beside_a_geographic_terrain_is_refused(tmp_path):
    sc = {"name": "td", "world": {"resolution": [2000, 2000, 50], "terrain": {
        "source": "topobathy", "region": [-124.6, -124.0, 48.2, 48.5], "min_altitude_m": 10}},
        "start": [3000, 3000, -60], "goal": [30000, 20000, -60], "datum": {"lat": 43.1, "lon": 5.9}}
    p = tmp_path / "td.yaml"
    p.write_text(yaml.safe_dump(sc))
    msg = assert_contract(run_cli(["plan", str(p), "--export", str(tmp_path / "x.gpx")]), 2, "datum", tmp_path)
    assert "remove 'datum'" in msg and not (tmp_path / "x.gpx").exists()
