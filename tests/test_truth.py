"""The ``truth:`` world beside the prior: schema, the truth world's grid and clearance, map_errors, plans unchanged."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ftastar.errors import InputError
from ftastar.pipeline import prepare, run
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.truth import TruthSpec, build_truth_world, map_errors, truth_as_scenario, truth_spec_as_world

PRIOR = [
    {"type": "sphere", "center": [20.0, 20.0, 10.0], "radius": 4.0},  # right
    {"type": "box", "min": [28.0, 4.0, 2.0], "max": [34.0, 10.0, 8.0]},  # charted 2 m east of the real one
    {"type": "ellipsoid", "center": [12.0, 32.0, 10.0], "radii": [3.0, 2.0, 4.0]},  # charted 1.5 x too big
    {"type": "sphere", "center": [30.0, 32.0, 14.0], "radius": 2.5},  # a phantom
]
TRUTH = [
    {"type": "sphere", "center": [20.0, 20.0, 10.0], "radius": 4.0},
    {"type": "box", "min": [26.0, 4.0, 2.0], "max": [32.0, 10.0, 8.0]},
    {"type": "ellipsoid", "center": [12.0, 32.0, 10.0], "radii": [2.0, 4.0 / 3.0, 8.0 / 3.0]},
    {"type": "cylinder", "center": [20.0, 8.0], "radius": 2.0, "z_min": -1.0, "z_max": 12.0},  # missing
]


def scenario_dict(truth: dict | None = None, **world) -> dict:
    w = {"size": [40.0, 40.0, 20.0], "resolution": 1.0, "obstacles": PRIOR, **world}
    d = {"name": "truth-test", "world": w, "start": [4.0, 20.0, 10.0], "goal": [36.0, 20.0, 10.0],
         "planner": {"name": "astar"}}
    if truth is not None:
        d["truth"] = truth
    return d


@pytest.fixture(scope="module")
def sc():
    return scenario_from_dict(scenario_dict({"obstacles": TRUTH}))


@pytest.fixture(scope="module")
def truth_world(sc):
    return build_truth_world(sc)


def test_truth_world_is_on_the_prior_grid_uninflated(sc, truth_world):
    prior = prepare(scenario_from_dict(scenario_dict())).world
    assert truth_world.grid.shape == prior.grid.shape
    assert np.array_equal(truth_world.grid.origin, prior.grid.origin)
    assert np.array_equal(truth_world.grid.resolution, prior.grid.resolution)
    assert truth_world.inflation_m == 0.0 and truth_world.storage == "sparse"
    assert len(truth_world.obstacles) == len(TRUTH)
    # raw occupancy: a voxel centre is blocked exactly when it lies inside a real obstacle
    idx = np.argwhere(np.ones(truth_world.grid.shape, bool))
    centres = truth_world.grid.voxel_to_world(idx)
    inside = np.min([obstacle_from_spec(o).signed_distance(centres[:, 0], centres[:, 1], centres[:, 2])
                     for o in TRUTH], axis=0) <= 0
    assert np.array_equal(~truth_world.is_free(centres), inside)


def test_truth_clearance_is_the_true_signed_distance(truth_world):
    rng = np.random.default_rng(3)
    P = rng.uniform([0, 0, 0], [40, 40, 20], size=(500, 3))
    oracle = np.min([obstacle_from_spec(o).signed_distance(P[:, 0], P[:, 1], P[:, 2]) for o in TRUTH], axis=0)
    assert np.allclose(truth_world.clearance(P), oracle, atol=1e-9)
    # the truth differs from the prior: the missing column is an obstacle only in the truth
    assert truth_world.clearance([[20.0, 8.0, 5.0]])[0] < 0


def test_no_truth_gives_none_and_keeps_the_hash():
    plain = scenario_from_dict(scenario_dict())
    assert build_truth_world(plain) is None
    assert "truth" not in plain.model_dump(mode="json")
    explicit = scenario_from_dict({**scenario_dict(), "truth": None})
    assert explicit.content_hash() == plain.content_hash()
    me = map_errors(plain)
    assert (me["n_missing"], me["n_shifted"], me["n_scaled"], me["n_phantom"], me["seabed"]) == (0, 0, 0, 0, None)


def test_truth_spec_as_world_and_truth_as_scenario(sc):
    ws = truth_spec_as_world(sc)
    assert ws.size == sc.world.size and ws.resolution == sc.world.resolution
    assert [o.model_dump(mode="json") for o in ws.obstacles] == [o.model_dump(mode="json") for o in sc.truth.obstacles]
    ts = truth_as_scenario(sc)
    assert ts.truth is None and ts.world.obstacles == sc.truth.obstacles and ts.start == sc.start
    assert isinstance(sc.truth, TruthSpec)


def test_map_errors_classifies_each_obstacle(sc):
    me = map_errors(sc)
    json.dumps(me)  # JSON-able
    assert (me["n_missing"], me["n_shifted"], me["n_scaled"], me["n_phantom"]) == (1, 1, 1, 1)
    assert me["missing"][0]["index"] == 3 and me["missing"][0]["type"] == "cylinder"
    sh = me["shifted"][0]
    assert (sh["index"], sh["prior_index"], sh["type"]) == (1, 1, "box")
    assert sh["shift_m"] == [2.0, 0.0, 0.0] and sh["distance_m"] == 2.0
    sc_ = me["scaled"][0]
    assert (sc_["index"], sc_["prior_index"]) == (2, 2)
    assert sc_["scale"] == pytest.approx(1.5, abs=1e-6)
    assert me["phantom"][0]["index"] == 3 and me["phantom"][0]["centre"] == [30.0, 32.0, 14.0]
    assert me["seabed"] is None


def test_map_errors_does_not_depend_on_list_order(sc):
    rev = scenario_from_dict(scenario_dict({"obstacles": TRUTH[::-1]}, obstacles=PRIOR[::-1]))
    a, b = map_errors(sc), map_errors(rev)
    for k in ("n_missing", "n_shifted", "n_scaled", "n_phantom"):
        assert a[k] == b[k]
    assert a["shifted"][0]["shift_m"] == b["shifted"][0]["shift_m"]


@pytest.mark.parametrize("key,value", [("size", [40.0, 40.0, 21.0]), ("origin", [0.0, 1.0, 0.0]), ("resolution", 2.0)])
def test_truth_grid_must_match(key, value):
    with pytest.raises(InputError) as ei:
        scenario_from_dict(scenario_dict({"obstacles": TRUTH, key: value}))
    assert ei.value.field == f"truth.{key}"
    assert "must match world" in str(ei.value)


def test_truth_grid_equal_to_the_prior_is_accepted():
    sc = scenario_from_dict(scenario_dict({"obstacles": [], "size": [40, 40, 20], "origin": [0, 0, 0],
                                           "resolution": [1, 1, 1]}))
    assert build_truth_world(sc).grid.shape == (40, 40, 20)


@pytest.mark.parametrize("planner", ["astar", "improved-ft-astar"])
def test_plan_ignores_the_truth(sc, planner):
    plain = scenario_from_dict(scenario_dict())
    r1, m1 = run(prepare(plain), planner)
    r2, m2 = run(prepare(sc), planner)
    assert r1.found and r2.found
    assert np.array_equal(r1.waypoints, r2.waypoints)
    assert np.array_equal(r1.samples, r2.samples)
    assert m1["length_m"] == m2["length_m"]


def test_truth_currents_default_to_the_prior_s():
    cur = {"type": "uniform", "velocity": [0.2, 0.0, 0.0]}
    real = {"type": "uniform", "velocity": [0.0, -0.4, 0.0]}
    own = scenario_from_dict({**scenario_dict({"obstacles": TRUTH, "currents": real}), "currents": cur})
    inherited = scenario_from_dict({**scenario_dict({"obstacles": TRUTH}), "currents": cur})
    assert truth_as_scenario(own).currents.model_dump(mode="json")["velocity"] == [0.0, -0.4, 0.0]
    assert truth_as_scenario(inherited).currents.model_dump(mode="json")["velocity"] == [0.2, 0.0, 0.0]
    assert own.currents.model_dump(mode="json")["velocity"] == [0.2, 0.0, 0.0]  # planning keeps the prior's
