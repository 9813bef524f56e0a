"""Issue #12, world area: bad scenarios, obstacles, voxel maps, terrains and generator sizes.

Every case runs the real CLI in a subprocess (``tests/contract.py``) and asserts the
contract: exit code, one line naming the field, no traceback, no half-written file.
The overflowing-obstacle cases also assert the occupancy itself (library level).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from contract import assert_contract, run_cli
from ftastar.world.grid import VoxelGrid
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.world import build_world

START, GOAL = [5.0, 20.0, 20.0], [55.0, 20.0, 20.0]


def scenario(obstacles=(), world=None, **over) -> dict:
    w = {"size": [60, 40, 40], "resolution": 2.0, "obstacles": list(obstacles)}
    w.update(world or {})
    d = {"name": "contract-world", "world": w, "start": START, "goal": GOAL, "planner": {"name": "astar"}}
    d.update(over)
    return d


def write_yaml(tmp_path: Path, d: dict, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


def plan(tmp_path: Path, path: Path, *extra: str):
    return run_cli(["plan", str(path), "--json", "--out", str(tmp_path / "out"), *extra], cwd=tmp_path)


# ------------------------------------------------------------------ obstacles beyond int64 (silent wrong answers)
HUGE = {
    "cylinder z_max 1e19": {"type": "cylinder", "center": [5, 20], "radius": 4, "z_min": 0.0, "z_max": 1.0e19},
    "sphere radius 1e19": {"type": "sphere", "center": [30, 20, 20], "radius": 1.0e19},
    "sphere radius 1e300": {"type": "sphere", "center": [30, 20, 20], "radius": 1.0e300},
    "box +-1e19": {"type": "box", "min": [-1.0e19, -1.0e19, -1.0e19], "max": [1.0e19, 1.0e19, 1.0e19]},
    "box 0..1e19": {"type": "box", "min": [0.0, 0.0, 0.0], "max": [1.0e19, 1.0e19, 1.0e19]},
}


@pytest.mark.parametrize("ob", HUGE.values(), ids=HUGE.keys())
def test_huge_obstacle_blocks_the_voxels_it_covers(ob):
    sc = scenario_from_dict(scenario([ob]))
    world = build_world(sc.world)
    raw = VoxelGrid.interior(world.blocked_raw).astype(bool)
    g = world.grid
    ijk = np.argwhere(np.ones(g.shape, dtype=bool))
    c = g.voxel_to_world(ijk)
    inside = (world.obstacles[0].signed_distance(c[:, 0], c[:, 1], c[:, 2]) <= 0).reshape(g.shape)
    assert inside.any()
    np.testing.assert_array_equal(raw, inside)


@pytest.mark.parametrize("ob", HUGE.values(), ids=HUGE.keys())
def test_huge_obstacle_over_the_start_is_refused(tmp_path, ob):
    proc = plan(tmp_path, write_yaml(tmp_path, scenario([ob])))
    msg = assert_contract(proc, 2, names="start", out_dir=tmp_path)
    assert "inside an obstacle" in msg
    assert not (tmp_path / "out" / "result.json").exists()


def test_huge_slab_below_the_path_is_planned_around(tmp_path):
    slab = {"type": "box", "min": [-1.0e19, -1.0e19, -1.0e19], "max": [1.0e19, 1.0e19, 10.0]}
    proc = plan(tmp_path, write_yaml(tmp_path, scenario([slab])))
    assert_contract(proc, 0)
    import json

    res = json.loads(proc.stdout)
    assert res == json.loads((tmp_path / "out" / "result.json").read_text())
    samples = np.asarray(res["samples"])
    assert len(samples) > 1 and samples[:, 2].min() > 10.0


# ------------------------------------------------------------------ memory: estimate and refuse
def test_size_1e308_is_refused_with_an_estimate(tmp_path):
    proc = plan(tmp_path, write_yaml(tmp_path, scenario(world={"size": [1e308, 1e308, 1e308]})))
    msg = assert_contract(proc, 2, names="world.size", out_dir=tmp_path)
    assert re.search(r"needs about 10\^9\d\d bytes", msg)
    assert "negative" not in msg


def test_large_size_is_refused_with_an_estimate(tmp_path):
    proc = plan(tmp_path, write_yaml(tmp_path, scenario(world={"size": [1e5, 1e5, 1e4], "resolution": 1.0})))
    msg = assert_contract(proc, 2, names="world.resolution", out_dir=tmp_path)
    assert re.search(r"needs about [\d.]+ GiB", msg)


@pytest.mark.parametrize("dims", ["100000 100000 100000", "5000 5000 5000"])
def test_huge_voxel_map_header_is_refused_before_allocating(tmp_path, dims):
    (tmp_path / "m.3dmap").write_text(f"voxel {dims}\n1 1 1\n")
    d = {"name": "vm", "world": {"voxel_map": "m.3dmap"}, "start": [0.5, 0.5, 0.5], "goal": [3.5, 3.5, 3.5]}
    proc = plan(tmp_path, write_yaml(tmp_path, d))
    msg = assert_contract(proc, 2, out_dir=tmp_path)
    assert "m.3dmap" in msg or "world.voxel_map" in msg
    assert "GiB" in msg


def test_fine_topobathy_region_is_refused_with_an_estimate(tmp_path):
    d = {"name": "fine", "world": {"resolution": [20, 20, 1],
                                   "terrain": {"source": "topobathy", "region": [-125.9, -122.1, 48.05, 49.95]}},
         "start": [1000, 1000, -50], "goal": [5000, 5000, -50]}
    proc = plan(tmp_path, write_yaml(tmp_path, d))
    msg = assert_contract(proc, 2, names="world.resolution", out_dir=tmp_path)
    assert re.search(r"needs about [\d.]+ GiB", msg)


def test_generate_too_large_is_a_resource_error_not_an_infeasible_world(tmp_path):
    out = tmp_path / "gen.yaml"
    proc = run_cli(["generate", "--size", "20000", "20000", "1000", "--out", str(out)], cwd=tmp_path)
    msg = assert_contract(proc, 2, names="size", out_dir=tmp_path)
    assert "GiB" in msg
    assert not out.exists()


# ------------------------------------------------------------------ hostile or broken scenario files
def _deep(n: int) -> str:
    return "[" * n + "1" + "]" * n


BAD_FILES = {
    "binary": (b"name: x\nworld: {size: [10, 10, 10]}\n\xff\xfe\x00\x81start: [1, 1, 1]\n", "s.yaml"),
    "deep start": (("name: x\nworld: {size: [10, 10, 10]}\ngoal: [5, 5, 5]\nstart: " + _deep(100_000) + "\n").encode(),
                   "s.yaml"),
    "duplicate key": (b"name: x\nworld: {size: [10, 10, 10]}\nstart: [1, 1, 1]\nstart: [2, 2, 2]\ngoal: [5, 5, 5]\n",
                      "duplicate"),
    "alias bomb": (("a: &a [x, x, x, x, x, x, x, x, x, x]\n"
                    + "".join(f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n"
                              for p, c in zip("abcdefgh", "bcdefghi", strict=True))
                    + "name: x\nworld: {size: [10, 10, 10]}\nstart: [1, 1, 1]\ngoal: [5, 5, 5]\n").encode(), "s.yaml"),
    "200k-element start": (("name: x\nworld: {size: [10, 10, 10]}\ngoal: [5, 5, 5]\nstart: ["
                            + ", ".join(["1"] * 200_000) + "]\n").encode(), "start"),
}


@pytest.mark.parametrize("content,names", BAD_FILES.values(), ids=BAD_FILES.keys())
def test_bad_scenario_file_is_one_line(tmp_path, content, names):
    p = tmp_path / "s.yaml"
    p.write_bytes(content)
    assert_contract(plan(tmp_path, p), 2, names=names, out_dir=tmp_path)


# ------------------------------------------------------------------ messages that tell the truth
def test_inflated_zone_message_does_not_contradict_itself(tmp_path):
    # 30 m voxels: the inflation includes the voxel half-diagonal (21.2 m), so the start can be
    # 37 m from the sphere while its voxel centre (z = 195 m) is 23 m from it, within the 23.25 m inflation
    d = {"name": "coarse", "world": {"size": [60, 300, 300], "resolution": [0.05, 30, 30], "obstacles": [
        {"type": "sphere", "center": [30, 165, 165], "radius": 7}]},
         "start": [30, 165, 209], "goal": [30, 15, 15]}
    msg = assert_contract(plan(tmp_path, write_yaml(tmp_path, d)), 2, names="start", out_dir=tmp_path)
    centre = float(re.search(r"is ([\d.]+) m from an obstacle surface", msg).group(1))
    infl = float(re.search(r"within the ([\d.]+) m", msg).group(1))
    own = float(re.search(r"the point itself is ([\d.]+) m clear", msg).group(1))
    assert centre <= infl < own
    assert "<" not in msg
    # anisotropic voxels: the nearest free voxel is searched in metres, not in voxels of the finest axis
    assert "the nearest free voxel centre is" in msg


# ------------------------------------------------------------------ terrain files
def _npz(tmp_path: Path, **arrays) -> Path:
    p = tmp_path / "t.npz"
    np.savez(p, **arrays)
    return p


def _terrain_case(tmp_path: Path, source: Path) -> Path:
    d = {"name": "t", "world": {"resolution": [10, 10, 2], "terrain": {"source": source.name, "cell_size_m": 10.0}},
         "start": [15, 15, -20], "goal": [45, 45, -20]}
    return write_yaml(tmp_path, d)


BAD_TERRAINS = {
    "object array": lambda: {"elevation": np.array([[1, "a"], [None, 2.0]], dtype=object)},
    "string array": lambda: {"elevation": np.array([["a", "b"], ["c", "d"]])},
    "all NaN": lambda: {"elevation": np.full((8, 8), np.nan)},
    "1-D": lambda: {"elevation": -50.0 * np.ones(8)},
    "3-D": lambda: {"elevation": -50.0 * np.ones((4, 4, 4))},
    "coordinates do not match": lambda: {"elevation": -50.0 * np.ones((8, 8)), "x_m": np.arange(5.0) * 10,
                                         "y_m": np.arange(8.0) * 10},
    "NaN coordinate": lambda: {"elevation": -50.0 * np.ones((8, 8)), "x_m": np.r_[np.arange(7.0), np.nan] * 10,
                               "y_m": np.arange(8.0) * 10},
    "no elevation": lambda: {"depth": -50.0 * np.ones((8, 8))},
}


@pytest.mark.parametrize("arrays", BAD_TERRAINS.values(), ids=BAD_TERRAINS.keys())
def test_bad_terrain_file_is_one_line(tmp_path, arrays):
    src = _npz(tmp_path, **arrays())
    assert_contract(plan(tmp_path, _terrain_case(tmp_path, src)), 2, names="world.terrain", out_dir=tmp_path)


def test_nan_heights_are_land_not_a_crash(tmp_path):
    e = -50.0 * np.ones((8, 8))
    e[:, :3] = np.nan  # a coast of no-data on the west side: land
    src = _npz(tmp_path, elevation=e)
    proc = plan(tmp_path, _terrain_case(tmp_path, src))
    msg = assert_contract(proc, 2, names="start", out_dir=tmp_path)
    assert "land" in msg


@pytest.mark.parametrize("storage", ["fast", "", 3])
def test_bad_world_storage_is_one_line_naming_it(tmp_path, storage):
    proc = plan(tmp_path, write_yaml(tmp_path, scenario(world={"storage": storage})))
    msg = assert_contract(proc, 2, names="world.storage", out_dir=tmp_path)
    assert "sparse" in msg and "dense" in msg  # what is allowed
