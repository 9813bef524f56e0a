"""The CLI's share of the bad-input campaign (issue #12), and its signal handling.

Every case is a real ``ftastar`` process: exit 2, one line naming the option, no traceback,
no half-written file.  Destinations are checked before any planning, so each case is quick.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from contract import ROOT, assert_contract, default_signals, run_cli


def small_scenario(d: Path) -> str:
    sc = {"name": "tiny", "world": {"size": [40, 30, 20], "resolution": 1.0, "obstacles": [
        {"type": "box", "min": [18, 0, 0], "max": [22, 18, 20]}]},
        "start": [5, 5, 10], "goal": [35, 5, 10], "vehicle": {"model": "px210"}}
    p = d / "tiny.yaml"
    p.write_text(yaml.safe_dump(sc))
    return str(p)


def _file(d: Path) -> str:
    p = d / "a-file"
    p.write_text("keep me\n")
    return str(p)


def _dir(d: Path) -> str:
    p = d / "a-dir"
    p.mkdir(exist_ok=True)
    return str(p)


def _binary(d: Path) -> str:
    p = d / "params.yaml"
    p.write_bytes(b"obstacles: 3\n\xff\xfe\x00binary")
    return str(p)


# Each case: (id, argv builder taking (tmp dir, scenario path), the option the message must name)
CASES = [
    ("param-bad-yaml", lambda d, s: ["plan", s, "--param", "heuristic_weight=[1,2"], "--param heuristic_weight"),
    ("param-no-equals", lambda d, s: ["plan", s, "--param", "heuristic_weight"], "--param"),
    ("param-empty-key", lambda d, s: ["plan", s, "--param", "=3"], "--param"),
    ("param-twice", lambda d, s: ["plan", s, "--param", "lam=1", "--param", "lam=2"], "--param lam"),
    ("plan-seed-negative", lambda d, s: ["plan", s, "--planner", "rrt", "--seed", "-1"], "--seed"),
    ("plan-seed-too-big", lambda d, s: ["plan", s, "--planner", "rrt", "--seed", str(2**32)], "--seed"),
    ("plan-seed-not-int", lambda d, s: ["plan", s, "--seed", "1.5"], "--seed"),
    ("track-seed-negative", lambda d, s: ["track", s, "--seed", "-1"], "--seed"),
    ("generate-seed-negative", lambda d, s: ["generate", "--seed", "-1"], "--seed"),
    ("plan-out-is-file", lambda d, s: ["plan", s, "--out", _file(d)], "--out"),
    ("plan-out-unwritable", lambda d, s: ["plan", s, "--out", "/proc/x"], "--out"),
    ("plan-html-is-dir", lambda d, s: ["plan", s, "--html", _dir(d)], "--html"),
    ("plan-html-dev-full", lambda d, s: ["plan", s, "--html", "/dev/full"], "--html"),
    ("plan-html-unwritable", lambda d, s: ["plan", s, "--html", "/proc/x/r.html"], "--html"),
    ("track-out-is-file", lambda d, s: ["track", s, "--out", _file(d)], "--out"),
    ("track-out-unwritable", lambda d, s: ["track", s, "--out", "/proc/x"], "--out"),
    ("track-html-is-dir", lambda d, s: ["track", s, "--html", _dir(d)], "--html"),
    ("track-html-dev-full", lambda d, s: ["track", s, "--html", "/dev/full"], "--html"),
    ("track-param-several-planners",
     lambda d, s: ["track", s, "--planner", "astar", "--planner", "ft-astar", "--param", "heuristic_weight=1.5"],
     "--param"),
    ("track-goal-tolerance-nan", lambda d, s: ["track", s, "--goal-tolerance", "nan"], "--goal-tolerance"),
    ("track-goal-tolerance-inf", lambda d, s: ["track", s, "--goal-tolerance", "inf"], "--goal-tolerance"),
    ("track-goal-tolerance-zero", lambda d, s: ["track", s, "--goal-tolerance", "0"], "--goal-tolerance"),
    ("track-goal-tolerance-negative", lambda d, s: ["track", s, "--goal-tolerance", "-2"], "--goal-tolerance"),
    ("compare-out-is-file", lambda d, s: ["compare", s, "--planners", "astar", "--out", _file(d)], "--out"),
    ("compare-html-dev-full", lambda d, s: ["compare", s, "--planners", "astar", "--out", str(d / "c"),
                                            "--html", "/dev/full"], "--html"),
    ("compare-seeds-zero", lambda d, s: ["compare", s, "--seeds", "0"], "--seeds"),
    ("generate-out-is-dir", lambda d, s: ["generate", "--out", _dir(d)], "--out"),
    ("generate-params-binary", lambda d, s: ["generate", "--params", _binary(d)], "--params"),
    ("generate-params-missing", lambda d, s: ["generate", "--params", str(d / "nope.yaml")], "--params"),
    ("generate-resolution-nan", lambda d, s: ["generate", "--resolution", "nan"], "--resolution"),
    ("generate-density-inf", lambda d, s: ["generate", "--density", "inf"], "--density"),
    ("generate-clutter-negative", lambda d, s: ["generate", "--clutter", "-0.5"], "--clutter"),
    ("generate-size-zero", lambda d, s: ["generate", "--size", "0", "10", "10"], "--size"),
    ("results-bins-negative", lambda d, s: ["results", str(d / "r.sqlite"), "--bins", "-3"], "--bins"),
    ("results-bins-zero", lambda d, s: ["results", str(d / "r.sqlite"), "--bins", "0"], "--bins"),
    ("results-plot-txt", lambda d, s: ["results", str(d / "r.sqlite"), "--plot", str(d / "x.txt")], "--plot"),
    ("results-plot-unwritable", lambda d, s: ["results", str(d / "r.sqlite"), "--plot", "/proc/x/p.png"], "--plot"),
    ("results-export-txt", lambda d, s: ["results", str(d / "r.sqlite"), "--export", str(d / "x.txt")], "--export"),
    ("results-export-unwritable", lambda d, s: ["results", str(d / "r.sqlite"), "--export", "/proc/x/e.csv"],
     "--export"),
    ("sweep-workers-too-many", lambda d, s: ["sweep", str(d / "spec.yaml"), "--workers", "64"], "--workers"),
    ("sweep-workers-zero", lambda d, s: ["sweep", str(d / "spec.yaml"), "--workers", "0"], "--workers"),
    ("sweep-workers-negative", lambda d, s: ["sweep", str(d / "spec.yaml"), "--workers", "-2"], "--workers"),
    ("sweep-timeout-nan", lambda d, s: ["sweep", str(d / "spec.yaml"), "--timeout", "nan"], "--timeout"),
    ("plan-max-memory-unit", lambda d, s: ["plan", s, "--max-memory", "12Q"], "--max-memory"),
    ("plan-max-memory-tiny", lambda d, s: ["plan", s, "--max-memory", "10K"], "--max-memory"),
    ("plan-max-memory-percent", lambda d, s: ["plan", s, "--max-memory", "250%"], "--max-memory"),
    ("track-max-memory-negative", lambda d, s: ["track", s, "--max-memory", "-1G"], "--max-memory"),
    ("voxelbench-limit-negative", lambda d, s: ["voxelbench", "m.3dmap", "m.3dscen", "--limit", "-1"], "--limit"),
    ("voxelbench-stride-zero", lambda d, s: ["voxelbench", "m.3dmap", "m.3dscen", "--stride", "0"], "--stride"),
    ("hybrid-heading-bins-zero", lambda d, s: ["plan", s, "--planner", "hybrid-ft-astar", "--param", "heading_bins=0"],
     "planner.heading_bins"),
    ("hybrid-primitive-length-zero", lambda d, s: ["plan", s, "--planner", "hybrid-ft-astar", "--param",
                                                   "primitive_length_m=0"], "planner.primitive_length_m"),
    ("hybrid-primitive-too-short", lambda d, s: ["plan", s, "--planner", "hybrid-ft-astar", "--param",
                                                 "primitive_length_m=0.05"], "planner.primitive_length_m"),
]


@pytest.mark.parametrize("build,names", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_cli_input_is_one_line_exit_2(tmp_path, build, names):
    scen = small_scenario(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    argv = build(tmp_path, scen)
    made = {p for p in tmp_path.rglob("*")}
    proc = run_cli(argv, cwd=tmp_path)
    assert_contract(proc, code=2, names=names, out_dir=tmp_path)
    # nothing written: existing files unchanged, no new file or directory
    assert {p for p in tmp_path.rglob("*")} == made
    for p, data in before.items():
        assert p.read_bytes() == data


def test_workers_message_gives_the_core_count(tmp_path):
    msg = assert_contract(run_cli(["sweep", str(tmp_path / "s.yaml"), "--workers", "64"]), names="--workers")
    assert f"{os.cpu_count()} cores" in msg


def test_plot_message_lists_the_allowed_extensions(tmp_path):
    msg = assert_contract(run_cli(["results", "r.sqlite", "--plot", str(tmp_path / "x.txt")]), names="--plot")
    for ext in ("png", "pdf", "svg"):
        assert ext in msg


def test_param_yaml_error_names_the_parameter():
    msg = assert_contract(run_cli(["plan", "--param", "heuristic_weight=[1,2"]), names="--param heuristic_weight")
    assert "invalid YAML" in msg


@pytest.mark.parametrize("command,blocked", [("plan", "scene.png"), ("track", "heading.png")])
def test_output_dir_files_are_checked_before_planning(tmp_path, command, blocked):
    """A file the command would write inside --out that cannot be replaced is refused up front."""
    scen = small_scenario(tmp_path)
    out = tmp_path / "o"
    out.mkdir()
    (out / blocked).mkdir()  # a directory where the command writes a file
    (out / "old.json").write_text("old")
    proc = run_cli([command, scen, "--out", str(out)])
    msg = assert_contract(proc, code=2, names="--out", out_dir=tmp_path)
    assert blocked in msg
    assert sorted(p.name for p in out.iterdir()) == sorted([blocked, "old.json"])


def _wait_until_running(proc: subprocess.Popen, marker: str, timeout: float = 60.0) -> None:
    """Until the command is past its imports: ``marker`` (a library only a command loads) is mapped."""
    t0 = time.monotonic()
    maps = Path(f"/proc/{proc.pid}/maps")
    while time.monotonic() - t0 < timeout and proc.poll() is None:
        if marker in maps.read_text(errors="replace"):
            time.sleep(1.5)
            return
        time.sleep(0.05)
    raise AssertionError(f"the command did not start (exit {proc.poll()})")


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see the command start")
@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_signal_stops_a_long_command_cleanly(tmp_path, sig, code):
    """Ctrl-C / kill during a long Python-level command (drawing 100k obstacles, about a minute):
    exit 128 + signal, one line, no output file and no temporary file left.

    (A signal inside the compiled A* search is the kernel's concern, tested with the search.)
    """
    out = tmp_path / "g.yaml"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "ftastar.cli.main", "generate", "--obstacles", "100000",
                             "--check", "endpoints", "--size", "4000", "4000", "200", "--resolution", "20",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            preexec_fn=default_signals)
    try:
        _wait_until_running(proc, "pydantic_core")
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    done = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    msg = assert_contract(done, code=code, out_dir=tmp_path)
    assert msg == "ftastar: interrupted"
    assert len(stderr.decode().strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,names", [
    (["plan", "paper-6", "--planner", "astar", "--param", "heuristic_weight=[1,2"], "--param heuristic_weight"),
    (["plan", "paper-6", "--planner", "rrt", "--seed", "-1"], "--seed"),
    (["plan", "no-such-scenario.yaml"], "scenario"),
])
def test_contract_holds_in_a_fresh_process(argv, names):
    """The campaign runs in-process for speed; a few cases through a real interpreter start keep that honest."""
    from contract import assert_contract, run_cli

    assert_contract(run_cli(argv, isolated=True), 2, names=names)


def test_memory_cap_stops_the_search_with_exit_3_and_says_how_far_it_got(tmp_path):
    """A cap below what the search needs is a normal 'limit' result (exit 3, one line), not an OOM kill."""
    proc = run_cli(["plan", "paper-6", "--max-memory", "140M"], cwd=tmp_path)
    assert proc.returncode == 3, proc.stderr
    out = proc.stdout.decode()
    assert b"Traceback" not in proc.stderr
    assert "memory limit" in out and "expansions" in out and "--max-memory" in out


def test_goal_heading_needing_a_loop_larger_than_the_world_is_exit_3_and_says_why(tmp_path):
    """A tiny world where the vehicle cannot turn: a normal 'no path' (exit 3, one line), not a crash."""
    sc = {"name": "pen", "world": {"size": [30, 14, 8], "resolution": 1.0, "obstacles": []},
          "start": [6, 7, 4], "goal": [24, 7, 4], "goal_heading_deg": 180.0, "vehicle": {"model": "px210"}}
    p = tmp_path / "pen.yaml"
    p.write_text(yaml.safe_dump(sc))
    proc = run_cli(["plan", str(p), "--planner", "hybrid-ft-astar", "--param", "heading_bins=16"], cwd=tmp_path)
    assert proc.returncode == 3, proc.stderr
    assert b"Traceback" not in proc.stderr
    out = proc.stdout.decode() + proc.stderr.decode()
    assert "no flyable path" in out and "turning radius" in out
