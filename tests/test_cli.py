"""The command line, run as a user would (subprocess), with its exit codes."""

import json
import subprocess
import sys

import pytest
import yaml

from conftest import voxel3d


def ftastar(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "ftastar.cli.main", *args], capture_output=True, text=True,
                          timeout=timeout)


def small(tmp_path, **over):
    d = {"name": "small", "world": {"size": [120, 100, 40], "resolution": 1.0, "obstacles": [
        {"type": "box", "min": [50, 0, 0], "max": [60, 55, 40]},
        {"type": "sphere", "center": [90, 60, 20], "radius": 8}]},
        "start": [20, 20, 20], "goal": [100, 25, 20], "vehicle": {"model": "px210"}}
    d.update(over)
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_plan_json_has_the_documented_keys(tmp_path):
    r = ftastar("plan", str(small(tmp_path)), "--json", "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    o = json.loads(r.stdout)
    for k in ("scenario", "planner", "found", "length_m", "expanded_nodes", "search_time_s", "total_time_s",
              "waypoints", "min_clearance_m", "samples"):
        assert k in o
    assert o["found"] and o["planner"] == "astar"
    import numpy as np

    S = np.array(o["samples"])
    assert np.linalg.norm(np.diff(S, axis=0), axis=1).max() <= 0.5 + 1e-9
    assert np.allclose(S[0], o["start"]) and np.allclose(S[-1], o["goal"])
    assert len(o["samples_heading_deg"]) == len(S) == len(o["samples_pitch_deg"])
    assert o["min_clearance_m"] >= o["vehicle_radius_m"]
    assert (tmp_path / "o" / "result.json").is_file() and (tmp_path / "o" / "scene.png").stat().st_size > 10_000


def test_plan_human_summary_and_planner_choice(tmp_path):
    r = ftastar("plan", str(small(tmp_path)), "--planner", "ft-astar")
    assert r.returncode == 0, r.stderr
    assert "length" in r.stdout and "ft-astar" in r.stdout


def test_no_path_exits_3(tmp_path):
    p = small(tmp_path, world={"size": [120, 100, 40], "resolution": 1.0,
                               "obstacles": [{"type": "box", "min": [50, -1, -1], "max": [60, 101, 41]}]})
    r = ftastar("plan", str(p), "--json")
    assert r.returncode == 3, r.stderr
    o = json.loads(r.stdout)
    assert o["found"] is False and "no path" in o["message"]


@pytest.mark.parametrize("args,needle", [
    (["plan", "no-such-scenario"], "neither a file nor a bundled scenario"),
    (["plan", "paper-6", "--planner", "dijkstra9"], "unknown planner"),
    (["plan", "paper-6", "--param", "bogus=1"], "planner.bogus"),
])
def test_bad_input_exits_2_with_one_line(args, needle):
    r = ftastar(*args)
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_bad_yaml_value_names_field(tmp_path):
    p = small(tmp_path, start=[5, 5, 99])
    r = ftastar("plan", str(p))
    assert r.returncode == 2 and "start:" in r.stderr and "outside the world box" in r.stderr


def test_scenarios_lists_bundled():
    r = ftastar("scenarios")
    assert r.returncode == 0 and "paper-6" in r.stdout and "paper-10" in r.stdout


def test_voxelbench_cli(tmp_path):
    m, s = voxel3d("Simple")
    r = ftastar("voxelbench", str(m), str(s), "--limit", "20", "--stride", "500", "--json")
    assert r.returncode == 0, r.stderr
    o = json.loads(r.stdout)
    assert o["summary"]["scenarios"] == 20 and o["summary"]["mismatches"] == 0
    bad = tmp_path / "bad.3dscen"
    bad.write_text("version 1\nx\n1 2 3\n")
    r = ftastar("voxelbench", str(m), str(bad))
    assert r.returncode == 2 and "bad.3dscen:3" in r.stderr
