"""CLI polish of issue #17: --export on plan and track (what is written, what is printed), --quiet,
help text on the new options, and ``make demo`` writing under the path it prints."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from contract import ROOT, run_cli


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("polish")
    sc = {"name": "polish", "world": {"size": [40, 24, 14], "resolution": 1.0,
                                      "obstacles": [{"type": "box", "min": [18, 0, 0], "max": [22, 14, 14]}]},
          "start": [4, 4, 7], "goal": [36, 6, 7], "planner": {"name": "astar"}, "datum": {"lat": -33.85, "lon": 151.25}}
    p = d / "polish.yaml"
    p.write_text(yaml.safe_dump(sc))
    return p


def _wrote(stdout: bytes) -> list[str]:
    lines = [ln for ln in stdout.decode().splitlines() if ln.startswith("wrote ")]
    assert len(lines) == 1, stdout.decode()
    return lines[0].removeprefix("wrote ").split(", ")


def test_plan_export_prints_what_it_wrote_and_json_stays_json(scenario, tmp_path):
    exports = [tmp_path / "p.csv", tmp_path / "p.geojson", tmp_path / "p.yaml"]
    r = run_cli(["plan", str(scenario), *[a for p in exports for a in ("--export", str(p))]])
    assert r.returncode == 0, r.stderr
    assert _wrote(r.stdout) == [str(p) for p in exports] and all(p.is_file() for p in exports)
    r = run_cli(["plan", str(scenario), "--json", "--export", str(tmp_path / "j.kml")])
    obj = json.loads(r.stdout)  # nothing but the JSON object on stdout
    assert (tmp_path / "j.kml").is_file()
    # the JSON follows the frame convention: lat, lon, depth per sample, as many as samples
    assert len(obj["samples_latlon"]) == len(obj["samples"]) == len(obj["samples_heading_bearing_deg"])
    assert obj["frame"]["origin_lat"] == pytest.approx(-33.85)
    assert obj["start_latlon"] == pytest.approx(obj["samples_latlon"][0], abs=1e-7)
    assert obj["samples_latlon"][0][2] == pytest.approx(14 - obj["samples"][0][2])  # depth = surface - z
    rows = list(csv.DictReader(exports[0].open()))
    assert len(rows) == len(obj["samples"])


def test_quiet_plan_export_prints_nothing(scenario, tmp_path):
    r = run_cli(["plan", str(scenario), "--quiet", "--export", str(tmp_path / "q.gpx")])
    assert r.returncode == 0 and r.stdout == b"" and r.stderr == b""
    assert (tmp_path / "q.gpx").stat().st_size > 0


def test_track_export_names_flight_and_plan(scenario, tmp_path):
    r = run_cli(["track", str(scenario), "--export", str(tmp_path / "t.csv")])
    assert r.returncode in (0, 4), r.stderr
    assert _wrote(r.stdout) == [str(tmp_path / "t.csv"), str(tmp_path / "t.plan.csv")]
    flown = list(csv.DictReader((tmp_path / "t.csv").open()))
    plan = list(csv.DictReader((tmp_path / "t.plan.csv").open()))
    t = np.array([float(x["t_s"]) for x in flown])
    assert np.all(np.diff(t) > 0) and len(flown) != len(plan)
    assert float(plan[0]["x_m"]) == 4.0 and float(plan[-1]["x_m"]) == 36.0
    # several planners: the planner's name goes before the extension
    r = run_cli(["track", str(scenario), "--planner", "astar", "--planner", "ft-astar", "--quiet",
                 "--export", str(tmp_path / "m.bhv")])
    assert r.returncode in (0, 4), r.stderr
    assert r.stdout == b""
    for name in ("m.astar.bhv", "m.astar.plan.bhv", "m.ft-astar.bhv", "m.ft-astar.plan.bhv"):
        assert "points" in (tmp_path / name).read_text()
    assert not (tmp_path / "m.bhv").exists()


def test_export_option_documents_every_format():
    from ftastar.export import EXPORT_FORMATS

    for command in ("plan", "track"):
        r = run_cli([command, "--help"])
        text = " ".join(r.stdout.decode().split())
        assert r.returncode == 0 and "--export FILE" in text
        assert all(ext in text for ext in EXPORT_FORMATS), text


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_demo_writes_under_the_path_it_prints(tmp_path):
    out = tmp_path / "demo-here"
    stamp = tmp_path / "installed"  # a fresh install stamp: the dry run lists only the demo's own commands
    stamp.touch()
    r = subprocess.run(["make", "-n", "demo", f"DEMO_OUT={out}", f"STAMP={stamp}"], cwd=ROOT, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    cmds = [ln for ln in r.stdout.splitlines() if "ftastar " in ln]
    assert len(cmds) == 3
    for ln in cmds:
        dest = ln.split("--out ")[1].split()[0]
        assert dest == str(out) or dest.startswith(str(out) + "/"), ln
    assert f"written to {out} " in r.stdout
