"""The block store against the dense build (its oracle): occupancy bit for bit, fields, path costs, budget.

The dense layout (``world.storage = dense``: padded arrays over the whole volume,
rasterized as before the store existed) is the oracle: the sparse store must give
the same occupancy voxel for voxel, the same safety field and, for every planner,
the same path to 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftastar.experiments.generator import generate
from ftastar.fields import SafetyFieldParams, safety_field
from ftastar.fields.safety import Motion, build_safety_field
from ftastar.pipeline import prepare, run
from ftastar.search import space_for
from ftastar.world.scenario import load_scenario, scenario_from_dict
from ftastar.world.store import dense_field_from_blocks, dense_from_blocks
from ftastar.world.world import build_world

GRID_PLANNERS = ["astar", "ft-astar", "improved-ft-astar"]
#: the grid answer is compared; the improved FT-A*'s kinodynamic fallback has a wall-clock budget
#: (its own dense-vs-sparse check is on paper-6 below, where it never reaches the budget)
GRID_PARAMS = {"improved-ft-astar": {"kinodynamic_fallback": False}}


def _with_storage(sc, storage: str):
    d = sc.model_dump(mode="python", exclude_none=True)
    d["world"]["storage"] = storage
    d.pop("source_path", None)
    return scenario_from_dict(d)


def _pair(sc):
    return prepare(_with_storage(sc, "dense")), prepare(_with_storage(sc, "sparse"))


def _generated(seed: int, **kw):
    params = {"obstacles": 12, "size": [96.0, 80.0, 48.0], "size_range": [3.0, 12.0]} | kw
    return generate(params, seed).scenario


def _world_pair(sc, edge=None):
    v = sc.vehicle
    from ftastar.pipeline import limits_of, vehicle_from_spec

    lim = limits_of(vehicle_from_spec(v), v)
    dense = build_world(sc.world, lim.radius_m, v.safety_margin_m, v.conservative_inflation, storage="dense")
    sparse = build_world(sc.world, lim.radius_m, v.safety_margin_m, v.conservative_inflation, storage="sparse")
    return dense, sparse


# ------------------------------------------------------------------ occupancy
@pytest.mark.parametrize("name", ["paper-6", "paper-10"])
def test_occupancy_equals_the_dense_build_on_the_paper_worlds(name):
    dense, sparse = _world_pair(load_scenario(name))
    assert sparse.storage == "sparse" and dense.storage == "dense"
    assert np.array_equal(dense_from_blocks(sparse.occupancy, sparse.grid), dense.blocked)
    # the store holds the surfaces only: a small fraction of a dense uint8 grid
    assert sparse.timings["stored_bytes"] < 0.2 * dense.grid.n_padded


@pytest.mark.parametrize("seed", range(12))
def test_occupancy_equals_the_dense_build_on_generated_worlds(seed):
    # odd sizes and anisotropic voxels exercise partial edge blocks
    sc = _generated(seed, size=[97.0, 61.0, 35.0], obstacles=10 + seed)
    d = sc.model_dump(mode="python", exclude_none=True)
    d["world"]["resolution"] = [1.0, 1.5, 0.75] if seed % 2 else 1.0
    d.pop("source_path", None)
    dense, sparse = _world_pair(scenario_from_dict(d))
    assert np.array_equal(dense_from_blocks(sparse.occupancy, sparse.grid), dense.blocked)


def test_occupancy_equals_the_dense_build_on_terrain(tmp_path):
    from ftastar.experiments.seabed import SeabedParams, generate_seabed, write_seabed

    nc = write_seabed(generate_seabed(SeabedParams(nx=90, ny=70, cell_size_m=2.0, relief_m=6.0, seed=4)),
                      tmp_path / "s.nc")
    d = {"name": "sb", "world": {"resolution": [2.0, 2.0, 1.0],
                                 "terrain": {"source": str(nc), "min_altitude_m": 3.0},
                                 "obstacles": [{"type": "sphere", "center": [60.0, 60.0, -70.0], "radius": 6.0}]},
         "start": [10.0, 10.0, -60.0], "goal": [150.0, 120.0, -60.0]}
    dense, sparse = _world_pair(scenario_from_dict(d))
    assert np.array_equal(dense_from_blocks(sparse.occupancy, sparse.grid), dense.blocked)


# ------------------------------------------------------------------ fields
@pytest.mark.parametrize("form,combine", [("surface", "sum"), ("surface", "max"), ("centre", "sum"),
                                          ("centre", "max")])
def test_block_field_equals_the_dense_field(form, combine):
    dense, sparse = _world_pair(_generated(3, obstacles=15))
    params = SafetyFieldParams(form=form, combine=combine, sigma_m=3.0)
    motion = Motion(1.5, 0.2, (20.0, 0.0, 0.0))
    ref, _ = build_safety_field(dense, params, motion)
    f = safety_field(sparse, params, motion)
    f.fill_all()
    got = dense_field_from_blocks(sparse.occupancy, sparse.grid, f.view())
    assert np.max(np.abs(got - ref)) <= 1e-6
    assert np.array_equal(got, ref)  # the same arithmetic: bit for bit


def test_block_field_is_filled_only_where_asked():
    _, sparse = _world_pair(load_scenario("paper-10"))
    f = safety_field(sparse, SafetyFieldParams(), Motion(1.0))
    p = np.array([[200.0, 200.0, 200.0], [5.0, 5.0, 5.0]])
    vals = f.at(sparse, p)
    n_blocks = int(np.prod(sparse.occupancy.nblocks))
    filled = int((f.view().slot != -1).sum())
    assert 0 < filled <= 2 * 27 < n_blocks
    dense_vals = build_safety_field(sparse, SafetyFieldParams(), Motion(1.0))[0]
    g = sparse.grid
    assert np.array_equal(vals, dense_vals.reshape(-1)[g.padded_flat_index(g.world_to_voxel(p))])


# ------------------------------------------------------------------ plans
def _same_plan(a, b):
    ra, ma = a
    rb, mb = b
    assert ra.status == rb.status
    assert ra.expanded_nodes == rb.expanded_nodes
    if ra.found:
        assert abs(ma["length_m"] - mb["length_m"]) <= 1e-9
        assert np.array_equal(ra.waypoints, rb.waypoints)


@pytest.mark.parametrize("planner", [*GRID_PLANNERS, "rrt-star", "aco", "hybrid-ft-astar"])
def test_every_planner_gives_the_dense_answer_on_paper_6(planner):
    d, s = _pair(load_scenario("paper-6"))
    params = {"max_time_s": 30.0, "max_iterations": 3000} if planner == "rrt-star" else None
    if planner == "aco":
        params = {"n_ants": 8, "max_iterations": 4}
    _same_plan(run(d, planner, params), run(s, planner, params))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper-8", "paper-10"])
@pytest.mark.parametrize("planner", GRID_PLANNERS)
def test_grid_planners_give_the_dense_answer_on_paper_8_10(name, planner):
    d, s = _pair(load_scenario(name))
    _same_plan(run(d, planner, GRID_PARAMS.get(planner)), run(s, planner, GRID_PARAMS.get(planner)))


@pytest.mark.parametrize("seed", [0, *(pytest.param(k, marks=pytest.mark.slow) for k in range(1, 6))])
def test_grid_planners_give_the_dense_answer_on_generated_worlds(seed):
    d, s = _pair(_generated(100 + seed, obstacles=20 + 5 * seed))
    for planner in [*GRID_PLANNERS, "ft-astar-risk"]:
        _same_plan(run(d, planner, GRID_PARAMS.get(planner)), run(s, planner, GRID_PARAMS.get(planner)))


@pytest.mark.slow
def test_grid_planners_give_the_dense_answer_on_200_generated_worlds():
    """The issue's acceptance: >= 200 generated worlds, every grid planner, cost equal to 1e-9."""
    compared = 0
    for seed in range(200):
        # small worlds (odd sizes: partial edge blocks), unchecked: a world without a path compares too
        sc = _generated(1000 + seed, obstacles=6 + seed % 25, size=[50.0 + seed % 7, 40.0, 28.0 + seed % 5],
                        size_range=[2.0, 8.0], check="none")
        d, s = _pair(sc)
        for planner in [*GRID_PLANNERS, "ft-astar-risk"]:
            _same_plan(run(d, planner, GRID_PARAMS.get(planner)), run(s, planner, GRID_PARAMS.get(planner)))
            compared += 1
    assert compared == 800


# ------------------------------------------------------------------ search state
@pytest.mark.slow
def test_search_state_is_reused_and_follows_the_touched_blocks():
    _, s = _pair(load_scenario("paper-10"))
    r1, m1 = run(s, "astar")
    sp = space_for(s.world)
    used = int(sp._alloc[0])
    n_blocks = len(sp._sslot)
    assert used < 0.2 * n_blocks  # a corner-to-corner search touches a small share of the blocks
    r2, m2 = run(s, "astar")  # the second query reuses every slot (generation stamps, no reset)
    assert int(sp._alloc[0]) == used
    assert m1["length_m"] == m2["length_m"] and r1.expanded_nodes == r2.expanded_nodes


def test_memory_budget_stops_the_search_with_a_limit():
    _, s = _pair(load_scenario("paper-6"))
    s.world.caches.max_state_bytes = 2_000_000  # about 30 blocks of search state
    r, _ = run(s, "astar")
    assert r.status == "limit"
    assert "memory" in r.message and "MB" in r.message
    assert space_for(s.world).state_bytes <= 2_000_000
