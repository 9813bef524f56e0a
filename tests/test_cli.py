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


# ------------------------------------------------------------------ parser and polish
def test_every_argument_and_option_has_help():
    import argparse

    from ftastar.cli.main import build_parser, undocumented_arguments

    assert undocumented_arguments(build_parser()) == []
    toy = argparse.ArgumentParser(prog="toy")
    toy.add_argument("thing")
    toy.add_argument("--flag", help="documented")
    assert undocumented_arguments(toy) == ["toy thing"]  # the walk does see a missing help


def test_every_command_has_quiet_and_seed_is_bounded():
    from ftastar.cli.main import COMMANDS, build_parser

    p = build_parser()
    positionals = {"voxelbench": ["m.3dmap", "m.3dscen"], "sweep": ["spec.yaml"], "results": ["r.sqlite"],
                   "mission": ["m.yaml"]}
    for module in COMMANDS:
        assert p.parse_args([module.NAME, *positionals.get(module.NAME, []), "--quiet"]).quiet is True, module.NAME
    assert p.parse_args(["plan", "--seed", str(2**32 - 1)]).seed == 2**32 - 1


def test_version():
    from ftastar import __version__

    r = ftastar("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"ftastar {__version__}"


def test_param_values_are_yaml():
    from ftastar.cli.common import parse_params

    assert parse_params(["heuristic_weight=1.5", "field={amplitude: 5}", "x=[1, 2]", "name=a=b"]) == {
        "heuristic_weight": 1.5, "field": {"amplitude": 5}, "x": [1, 2], "name": "a=b"}


def test_progress_only_on_a_terminal():
    import argparse

    from ftastar.cli.common import show_progress

    class Stream:
        def __init__(self, tty):
            self.tty = tty

        def isatty(self):
            return self.tty

    assert show_progress(argparse.Namespace(quiet=False), Stream(True))
    assert not show_progress(argparse.Namespace(quiet=False), Stream(False))
    assert not show_progress(argparse.Namespace(quiet=True), Stream(True))


def test_summary_world_time_is_the_whole_world_build(capsys):
    from ftastar.cli.plan import print_summary

    o = {"scenario": "s", "planner": "astar", "found": True, "length_m": 10.0, "n_waypoints": 3, "turning_points": 1,
         "expanded_nodes": 5, "min_clearance_m": 1.0, "mean_clearance_m": 2.0, "max_turn_angle_deg": 3.0,
         "max_pitch_deg": 0.0, "search_time_s": 0.1, "total_time_s": 0.2, "process_time_s": 9.0,
         "world_timings_s": {"rasterize_s": 1.0, "inflate_s": 0.5, "world_total_s": 7.25}}
    print_summary(o)
    assert "world 7.25 s" in capsys.readouterr().out


@pytest.mark.slow
def test_plan_html_says_what_it_wrote_and_quiet_says_nothing(tmp_path):
    html = tmp_path / "r.html"
    r = ftastar("plan", str(small(tmp_path)), "--html", str(html))
    assert r.returncode == 0, r.stderr
    assert f"wrote {html}" in r.stdout and html.stat().st_size > 1000
    html.unlink()
    r = ftastar("plan", str(small(tmp_path)), "--html", str(html), "--quiet")
    assert r.returncode == 0, r.stderr
    assert r.stdout == "" and r.stderr == "" and html.is_file()


def test_track_out_says_what_it_wrote(tmp_path):
    out = tmp_path / "t"
    r = ftastar("track", str(small(tmp_path)), "--planner", "astar", "--out", str(out))
    assert r.returncode in (0, 4), r.stderr
    wrote = [ln for ln in r.stdout.splitlines() if ln.startswith("wrote ")]
    assert len(wrote) == 1
    for name in ("track.json", "tracking_3d.png", "heading.png", "cross_track.png"):
        assert str(out / name) in wrote[0] and (out / name).is_file()
    assert not [p for p in out.iterdir() if ".part" in p.name]


def test_compare_log_has_no_progress_blob(tmp_path):
    r = ftastar("compare", str(small(tmp_path)), "--planners", "astar", "rrt", "--seeds", "2",
                "--out", str(tmp_path / "c"))
    assert r.returncode == 0, r.stderr
    assert "\r" not in r.stderr and r.stderr == ""
    assert "table4.md" in r.stdout


def test_outputs_get_the_usual_file_mode(tmp_path):
    """Atomic writes go through a temporary file; the result still gets 0666 & ~umask, not mkstemp's 0600."""
    import os
    import stat

    from ftastar.outputs import write_text

    old = os.umask(0o022)
    try:
        p = write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644
