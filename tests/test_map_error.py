"""Map-error generators: what apply_map_error does is what map_errors finds; seeded, endpoints free, generator + sweep."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from contract import run_cli
from ftastar.errors import InputError
from ftastar.experiments.generator import GeneratorParams, generate, generator_metadata, scenario_yaml
from ftastar.experiments.map_error import MapErrorSpec, apply_map_error, unseen_route_distance
from ftastar.pipeline import prepare
from ftastar.planners import make_planner
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.truth import build_truth_world, map_errors, obstacle_anchor, truth_as_scenario

GEN = {"size": [50.0, 50.0, 25.0], "obstacles": 16, "size_range": [3.0, 6.0], "endpoint_margin_m": 8.0}
STUDY = {"drop_fraction": 0.3, "shift_fraction": 0.1, "shift_m": 10.0}
MIXED = {"drop_fraction": 0.25, "shift_fraction": 0.2, "shift_m": 6.0, "shift_vertical": True, "scale_fraction": 0.25,
         "unseen_count": 2, "unseen_near_route_m": 4.0}


@pytest.fixture(scope="module")
def world_dict():
    g = generate(GEN, 3)
    assert g.meta["feasible"] is True
    return g.scenario.model_dump(mode="json")


@pytest.fixture(scope="module")
def mixed(world_dict):
    return apply_map_error(world_dict, MIXED, 11)


def _truth_prior(out: dict) -> tuple[list, list]:
    return out["truth"]["obstacles"], out["world"]["obstacles"]


@pytest.mark.parametrize("spec,seed", [(STUDY, 1), (STUDY, 2), (MIXED, 5)])
def test_map_errors_recovers_what_was_done(world_dict, spec, seed):
    out, rep = apply_map_error(world_dict, spec, seed)
    n = len(world_dict["world"]["obstacles"])
    if spec is STUDY:
        assert (len(rep.dropped), len(rep.shifted), len(rep.unseen)) == (round(0.3 * n), round(0.1 * n), 0)
    me = map_errors(scenario_from_dict(out))
    assert [m["index"] for m in me["missing"]] == sorted(rep.dropped + rep.unseen)
    assert me["n_phantom"] == 0
    assert {s["index"]: s["shift_m"] for s in me["shifted"]} == {s["index"]: s["shift_m"] for s in rep.shifted}
    found = {s["index"]: s["scale"] for s in me["scaled"]}
    assert set(found) == {s["index"] for s in rep.scaled}
    for s in rep.scaled:
        assert found[s["index"]] == pytest.approx(s["scale"], rel=2e-3)  # sizes are written to 1 mm


def test_shift_distance_and_direction(world_dict):
    out, rep = apply_map_error(world_dict, STUDY, 4)
    truth, prior = _truth_prior(out)
    kept = [i for i in range(len(truth)) if i not in rep.dropped]
    for s in rep.shifted:
        moved = obstacle_anchor(prior[kept.index(s["index"])]) - obstacle_anchor(truth[s["index"]])
        assert np.linalg.norm(moved) == pytest.approx(10.0, abs=2e-3)
        assert moved[2] == 0.0  # horizontal unless shift_vertical


def test_same_seed_same_bytes_other_seed_other_draw(world_dict):
    a, ra = apply_map_error(world_dict, MIXED, 11)
    b, rb = apply_map_error(world_dict, MIXED, 11)
    c, _ = apply_map_error(world_dict, MIXED, 12)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert ra.as_dict() == rb.as_dict()
    assert scenario_yaml(scenario_from_dict(a)) == scenario_yaml(scenario_from_dict(b))
    assert json.dumps(a, sort_keys=True) != json.dumps(c, sort_keys=True)


def test_endpoints_free_and_both_maps_crossable(mixed):
    out, rep = mixed
    sc = scenario_from_dict(out)
    for s in (sc, truth_as_scenario(sc)):
        setup = prepare(s)  # raises when an endpoint is blocked in the inflated occupancy
        assert make_planner("astar").plan(setup.problem).found
    truth, _ = _truth_prior(out)
    tw = build_truth_world(sc)
    assert np.all(tw.clearance([sc.start, sc.goal]) > 0)
    assert len(rep.unseen) == 2
    assert max(unseen_route_distance(rep, truth, sc.start, sc.goal)) <= 4.0 + 1e-3
    ends = np.asarray([sc.start, sc.goal])
    for i in rep.unseen:  # an unseen obstacle never covers an endpoint
        assert np.min(obstacle_from_spec(truth[i]).signed_distance(ends[:, 0], ends[:, 1], ends[:, 2])) > 0


def test_refuses_when_the_endpoints_cannot_be_kept_free(world_dict):
    huge = {"unseen_count": 1, "unseen_near_route_m": 0.0, "unseen_size_range": [60.0, 60.0], "max_tries": 2}
    with pytest.raises(InputError) as ei:
        apply_map_error(world_dict, huge, 0)
    assert ei.value.field == "map_error" and "start" in str(ei.value)


def test_refuses_a_scenario_that_already_has_a_truth(mixed):
    with pytest.raises(InputError) as ei:
        apply_map_error(mixed[0], STUDY, 0)
    assert ei.value.field == "map_error"


@pytest.mark.parametrize("bad,field", [({"drop_fraction": 1.2}, "drop_fraction"), ({"shift_fraction": 0.1}, None),
                                       ({"drop_fraction": 0.1, "drop_count": 2}, None),
                                       ({"scale_range": [1.2, 0.8]}, "scale_range"), ({"nope": 1}, "nope")])
def test_spec_validation(bad, field):
    with pytest.raises(InputError) as ei:
        apply_map_error({}, bad, 0)
    assert ei.value.field == ("map_error" if field is None else f"map_error.{field}")


def test_generator_map_error_keeps_the_drawn_world_as_truth(world_dict):
    g = generate({**GEN, "map_error": STUDY}, 3)
    sc = g.scenario
    assert sc.truth is not None
    assert [o.model_dump(mode="json") for o in sc.truth.obstacles] == world_dict["world"]["obstacles"]
    assert (sc.start, sc.goal) == (tuple(world_dict["start"]), tuple(world_dict["goal"]))
    meta = generator_metadata(sc)
    assert meta["map_error"]["n_dropped"] == round(0.3 * len(world_dict["world"]["obstacles"]))
    me = map_errors(sc)
    assert me["n_missing"] == meta["map_error"]["n_dropped"] and me["n_shifted"] == meta["map_error"]["n_shifted"]
    # a right map keeps the parameters (keys, hashes) of before map errors existed
    assert "map_error" not in GeneratorParams(**GEN).canonical()
    assert GeneratorParams(**GEN, map_error=STUDY).geometry_key() == GeneratorParams(**GEN).geometry_key()
    assert GeneratorParams(**GEN, map_error=STUDY).key() != GeneratorParams(**GEN).key()
    assert isinstance(GeneratorParams(**GEN, map_error=STUDY).map_error, MapErrorSpec)


def test_cli_generate_map_error_writes_both_byte_for_byte(tmp_path):
    args = ["generate", "--size", "50", "50", "25", "--obstacles", "16", "--size-range", "3", "6", "--seed", "3",
            "--params", str(tmp_path / "p.yaml"), "--map-error", "drop_fraction=0.3,shift_fraction=0.1,shift_m=10"]
    (tmp_path / "p.yaml").write_text("endpoint_margin_m: 8.0\n")
    a = run_cli([*args, "--out", str(tmp_path / "a.yaml"), "--map-error-report", str(tmp_path / "a.json")])
    b = run_cli([*args, "--out", str(tmp_path / "b.yaml")])
    assert a.returncode == 0 and b.returncode == 0, a.stderr
    assert (tmp_path / "a.yaml").read_bytes() == (tmp_path / "b.yaml").read_bytes()
    assert b"prior map: 5 dropped, 2 shifted" in a.stdout
    sc = scenario_from_dict(__import__("yaml").safe_load((tmp_path / "a.yaml").read_text()))
    rep = json.loads((tmp_path / "a.json").read_text())
    assert rep["map_errors"]["n_missing"] == rep["report"]["n_dropped"] == 5
    assert len(sc.truth.obstacles) == 16 and len(sc.world.obstacles) == 11


# ------------------------------------------------------------------ seabed errors
@pytest.fixture(scope="module")
def seabed_case(tmp_path_factory):
    from ftastar.experiments.seabed import SeabedParams, generate_seabed, seabed_scenario, write_seabed

    d = tmp_path_factory.mktemp("seabed")
    bed = generate_seabed(SeabedParams(nx=32, ny=32, cell_size_m=2.0, depth_m=30.0, relief_m=3.0, ridges=1,
                                       pinnacles=1, seed=5))
    write_seabed(bed, d / "bed.nc")
    prior = seabed_scenario(bed, "bed.nc", min_altitude_m=3.0, planner="astar")
    spec = {"seabed_bias_m": 2.0, "seabed_noise_m": 0.5, "check": "endpoints"}
    out, rep = apply_map_error(prior, spec, 9, terrain_out="truth-bed.npz", base_dir=str(d))
    return d, bed, prior, out, rep


def test_seabed_error_is_bias_plus_noise(seabed_case):
    d, bed, prior, out, rep = seabed_case
    truth_src = np.load(d / "truth-bed.npz")
    err = truth_src["elevation"] - bed.elevation_m  # rows = y, as written
    assert err.mean() == pytest.approx(2.0, abs=0.1)
    assert err.std() == pytest.approx(0.5, abs=0.1)
    assert out["world"]["terrain"] == prior["world"]["terrain"]  # the prior keeps its seabed
    assert out["truth"]["terrain"]["source"] == "truth-bed.npz" and rep.truth_seabed == "truth-bed.npz"
    me = map_errors(scenario_from_dict(out, str(d / "s.yaml")))
    assert me["seabed"]["bias_mean_m"] == pytest.approx(2.0, abs=0.1)
    assert me["seabed"]["rms_m"] == pytest.approx(np.sqrt(2.0 ** 2 + 0.5 ** 2), abs=0.15)
    # the same seed writes the same bytes
    apply_map_error(prior, rep.spec, 9, terrain_out="again.npz", base_dir=str(d))
    assert (d / "again.npz").read_bytes() == (d / "truth-bed.npz").read_bytes()


def test_seabed_truth_world_on_the_prior_grid(seabed_case):
    d, out = seabed_case[0], seabed_case[3]
    sc = scenario_from_dict(out, str(d / "s.yaml"))
    pw = prepare(sc).world
    tw = build_truth_world(sc)
    assert tw.grid.shape == pw.grid.shape
    assert np.array_equal(tw.grid.origin, pw.grid.origin) and np.array_equal(tw.grid.resolution, pw.grid.resolution)
    # the truth's clearance is the distance to the true seabed, about 2 m less than to the prior's
    rng = np.random.default_rng(0)
    P = np.column_stack([rng.uniform(10, 50, 50), rng.uniform(10, 50, 50), np.full(50, -10.0)])
    gap = pw.terrain.clearance(P) - tw.clearance(P)
    assert np.median(gap) == pytest.approx(2.0, abs=0.5)


def test_seabed_error_needs_a_terrain(world_dict):
    with pytest.raises(InputError) as ei:
        apply_map_error(world_dict, {"seabed_bias_m": 1.0}, 0, terrain_out="x.npz")
    assert ei.value.field == "map_error.seabed_bias_m"


def test_truth_seabed_of_another_area_is_refused(seabed_case):
    from ftastar.experiments.seabed import SeabedParams, generate_seabed, write_seabed

    d, prior = seabed_case[0], seabed_case[2]
    write_seabed(generate_seabed(SeabedParams(nx=24, ny=32, cell_size_m=2.0, depth_m=30.0, seed=1)), d / "other.nc")
    bad = {**prior, "truth": {"terrain": {**prior["world"]["terrain"], "source": "other.nc"}}}
    with pytest.raises(InputError) as ei:
        build_truth_world(scenario_from_dict(bad, str(d / "s.yaml")))
    assert ei.value.field == "truth.terrain" and "same area" in str(ei.value)


def test_sweep_generate_entries_take_map_error(tmp_path):
    from ftastar.experiments.sweep.expand import expand_sources
    from ftastar.experiments.sweep.spec import spec_from_dict

    spec = spec_from_dict({"name": "me", "planners": ["astar"], "scenarios": [
        {"generate": {**GEN, "count": 2, "map_error": [{"drop_fraction": 0.3}, STUDY]}},
        {"generate": {**GEN, "count": 2}}]})
    src = expand_sources(spec, tmp_path)
    assert len(src) == 6
    with_error = [s for s in src if "map_error" in s.generator]
    assert len(with_error) == 4 and {s.difficulty["map_drop_fraction"] for s in with_error} == {0.3}
    assert {s.difficulty["map_shift_m"] for s in with_error} == {None, 10.0}
    assert len({s.source_key for s in src}) == 6  # a map error is another world to run
    g = generate(with_error[-1].generator, with_error[-1].seed)  # what a sweep worker does
    assert g.scenario.truth is not None and g.meta["map_error"]["n_shifted"] == 2
    with pytest.raises(InputError) as ei:
        expand_sources(spec_from_dict({"name": "me", "planners": ["astar"], "scenarios": [
            {"generate": {**GEN, "map_error": {"drop_fraction": 2}}}]}), tmp_path)
    assert "map_error.drop_fraction" in ei.value.field


def test_generator_flags_a_world_whose_map_error_fails():
    huge = {"unseen_count": 1, "unseen_near_route_m": 0.0, "unseen_size_range": [60.0, 60.0], "max_tries": 1}
    g = generate({**GEN, "check": "endpoints", "map_error": huge}, 3)
    assert g.meta["feasible"] is False and g.meta["reason"].startswith("map_error:")
    assert g.scenario.truth is None and g.setup is None
    with pytest.raises(InputError):
        generate({**GEN, "check": "endpoints", "map_error": huge}, 3, strict_map_error=True)
