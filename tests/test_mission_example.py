"""The bundled harbour survey (examples/missions/): planned through the CLI, exported, clear of the wreck."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from pyproj import Transformer

from contract import run_cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "missions"


@pytest.mark.slow
def test_harbour_survey_plans_exports_and_avoids_the_wreck(tmp_path):
    gpx, table = tmp_path / "survey.gpx", tmp_path / "survey.csv"
    proc = run_cli(["mission", str(EXAMPLE / "harbour-survey.yaml"), "--json", "--out", str(tmp_path / "out"),
                    "--export", str(gpx), "--export", str(table)])
    assert proc.returncode == 0, proc.stderr.decode()
    obj = json.loads(proc.stdout)
    assert obj["found"] and [leg["kind"] for leg in obj["legs"]] == [
        "goto", "transit", "survey", "goto", "loiter", "goto", "surface"]
    assert sum(leg["kind"] in ("goto", "transit") for leg in obj["legs"]) >= 3
    survey = obj["legs"][2]
    assert survey["details"]["detours"] >= 1 and survey["details"]["coverage"] > 0.95
    assert all(leg["heading_jump_deg"] is None or leg["heading_jump_deg"] < 1.0 for leg in obj["legs"])
    assert (tmp_path / "out" / "mission.png").stat().st_size > 10_000 and gpx.stat().st_size > 0
    # the exported samples (lat/lon, read back with pyproj's own AEQD) never enter the wreck's no-go polygon
    ring = json.loads((EXAMPLE / "wreck-no-go.geojson").read_text())["features"][0]["geometry"]["coordinates"][0]
    with table.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) > 1000
    lat = np.array([float(r["lat"]) for r in rows])
    lon = np.array([float(r["lon"]) for r in rows])
    wreck = shapely.Polygon(ring)  # lon, lat
    assert not shapely.contains(wreck, shapely.points(np.column_stack([lon, lat]))).any()
    to_local = Transformer.from_crs("EPSG:4326", "+proj=aeqd +lat_0=50.78 +lon_0=-1.1 +datum=WGS84 +units=m",
                                    always_xy=True)
    x, y = to_local.transform(lon, lat)
    np.testing.assert_allclose(np.column_stack([x, y]), [[float(r["x_m"]), float(r["y_m"])] for r in rows], atol=0.1)


@pytest.mark.slow
def test_track_flies_the_whole_harbour_mission_clear_of_everything():
    proc = run_cli(["track", str(EXAMPLE / "harbour-survey.yaml"), "--json"])
    assert proc.returncode == 0, proc.stdout.decode()[-2000:] + proc.stderr.decode()
    flight = json.loads(proc.stdout)["flight"]
    assert flight["reached_goal"] and flight["reason"] != "collision"
    assert flight["min_clearance_flown_m"] > 0.0
