"""Issue #16, truth and map errors: bad ``truth:`` sections and ``--map-error`` options exit 2 naming the field.

Every case runs the CLI (``tests/contract.py``) and asserts the contract: the exit code, one
line naming the field, no traceback, no half-written file.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from contract import assert_contract, run_cli

OB = {"type": "sphere", "center": [20.0, 20.0, 10.0], "radius": 3.0}


def scenario(truth: dict) -> dict:
    return {"name": "contract-truth", "world": {"size": [40, 40, 20], "resolution": 1.0, "obstacles": [OB]},
            "start": [4.0, 20.0, 10.0], "goal": [36.0, 20.0, 10.0], "planner": {"name": "astar"}, "truth": truth}


TRUTH_CASES = {
    "size": ({"size": [40, 40, 30]}, "truth.size"),
    "origin": ({"origin": [5, 0, 0]}, "truth.origin"),
    "resolution": ({"resolution": 0.5}, "truth.resolution"),
    "resolution-axes": ({"resolution": [1, 1, 2]}, "truth.resolution"),
    "obstacle-bad-key": ({"obstacles": [{**OB, "colour": "red"}]}, "truth.obstacles[0].colour"),
    "obstacle-bad-radius": ({"obstacles": [{**OB, "radius": -1}]}, "truth.obstacles[0].radius"),
    "obstacle-bad-type": ({"obstacles": [{"type": "cone", "center": [1, 2, 3]}]}, "truth.obstacles[0]"),
    "unknown-key": ({"obstacles": [], "wrecks": 3}, "truth.wrecks"),
    "currents-type": ({"currents": {"type": "whirlpool"}}, "truth.currents"),
}


@pytest.mark.parametrize("case", sorted(TRUTH_CASES))
def test_bad_truth_exit_2(tmp_path, case):
    truth, field = TRUTH_CASES[case]
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(scenario(truth), sort_keys=False))
    out = tmp_path / "out"
    assert_contract(run_cli(["plan", str(p), "--html", str(out / "r.html")]), 2, names=field, out_dir=tmp_path)


@pytest.mark.parametrize("command", [["plan"], ["track"], ["compare", "--planners", "astar"]])
def test_truth_mismatch_refused_by_every_command(tmp_path, command):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(scenario({"size": [40, 41, 20]}), sort_keys=False))
    assert_contract(run_cli([command[0], str(p), *command[1:]]), 2, names="truth.size", out_dir=tmp_path)


GEN = ["generate", "--size", "40", "40", "20", "--obstacles", "3", "--size-range", "2", "3", "--check", "endpoints"]
MAP_ERROR_CASES = {
    "fraction-above-1": (["--map-error", "drop_fraction=1.5"], "--map-error.drop_fraction"),
    "fraction-negative": (["--map-error", "shift_fraction=-0.1,shift_m=3"], "--map-error.shift_fraction"),
    "shift-without-distance": (["--map-error", "shift_fraction=0.2"], "--map-error"),
    "shift-distance-negative": (["--map-error", "shift_fraction=0.2,shift_m=-4"], "--map-error.shift_m"),
    "scale-range-order": (["--map-error", "scale_fraction=0.2,scale_range=1.3:0.7"], "--map-error.scale_range"),
    "unknown-key": (["--map-error", "drop=0.3"], "--map-error.drop"),
    "not-key-value": (["--map-error", "drop_fraction"], "--map-error"),
    "count-and-fraction": (["--map-error", "drop_fraction=0.1,drop_count=1"], "--map-error"),
    "count-above-obstacles": (["--map-error", "drop_count=9"], "map_error.drop_count"),
    "seed-without-map-error": (["--map-error-seed", "3"], "--map-error-seed"),
    "seed-negative": (["--map-error", "drop_fraction=0.3", "--map-error-seed", "-1"], "--map-error-seed"),
    "report-extension": (["--map-error", "drop_fraction=0.3", "--map-error-report", "r.txt"], "--map-error-report"),
    "seabed-without-terrain": (["--map-error", "seabed_bias_m=2"], "map_error.seabed_bias_m"),
    "with-terrain": (["--terrain", "--out", "s.nc", "--map-error", "drop_fraction=0.3"], "--map-error"),
    "boundary-field-with-terrain": (["--terrain", "--out", "s.nc", "--boundary-field"], "--boundary-field"),
    "endpoints-cannot-stay-free": (["--map-error", "unseen_count=1,unseen_near_route_m=0,unseen_size_range=50:50"],
                                   "map_error"),
}


@pytest.mark.parametrize("case", sorted(MAP_ERROR_CASES))
def test_bad_map_error_exit_2(tmp_path, case):
    extra, field = MAP_ERROR_CASES[case]
    args = GEN if "--terrain" not in extra else ["generate"]
    proc = run_cli([*args, *extra, *([] if "--terrain" in extra else ["--out", "s.yaml"])], cwd=tmp_path)
    assert_contract(proc, 2, names=field, out_dir=tmp_path)
    assert not (tmp_path / "s.yaml").exists() and not (tmp_path / "s.nc").exists()


def test_truth_size_with_a_terrain_prior_exit_2(tmp_path):
    d = {"name": "t", "world": {"terrain": {"source": "topobathy", "region": [-124.0, -123.9, 48.1, 48.2]}},
         "start": [10.0, 10.0, -5.0], "goal": [20.0, 20.0, -5.0], "truth": {"size": [100, 100, 50]}}
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    assert_contract(run_cli(["plan", str(p)]), 2, names="truth.size", out_dir=tmp_path)
