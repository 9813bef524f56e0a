"""``world.boundary_field`` (D26): the world's faces as a source of the safety field, and nothing else."""

import math

import numpy as np
import pytest

from ftastar.errors import InputError
from ftastar.fields import Motion, SafetyFieldParams, safety_field
from ftastar.fields.safety import WorldFaces, build_safety_field, cell_bounds, safety_at_points
from ftastar.pipeline import prepare, run
from ftastar.planners.registry import make_planner
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.scenario import WorldSpec, scenario_from_dict
from ftastar.world.store import dense_field_from_blocks
from ftastar.world.update import apply_map_change, change_box_of
from ftastar.world.world import build_world

SIZE = (48.0, 40.0, 30.0)
OBSTACLES = [{"type": "sphere", "center": [24, 20, 15], "radius": 6},
             {"type": "box", "min": [3, 3, 3], "max": [8, 10, 9]}]  # near a corner: faces and obstacle overlap
MOTION = Motion(1.0, 0.3, (10.0, 0.0, 0.0))
PARAMS = SafetyFieldParams(sigma_m=2.5)


def _world(boundary_field: bool, storage: str = "sparse", obstacles=OBSTACLES):
    spec = WorldSpec(size=SIZE, resolution=1.0, obstacles=obstacles, storage=storage, boundary_field=boundary_field)
    return build_world(spec, 0.5, 0.5, True, storage=storage)


def _dense(world, params=PARAMS, motion=MOTION):
    f = safety_field(world, params, motion)
    f.fill_all()
    return dense_field_from_blocks(world.occupancy, world.grid, f.view())


def test_faces_distance_is_the_distance_to_the_outside():
    faces = WorldFaces((0.0, 0.0, 0.0), SIZE)
    rng = np.random.default_rng(4)
    p = rng.uniform(-5, 55, size=(500, 3))
    d = faces.signed_distance(p[:, 0], p[:, 1], p[:, 2])
    inside = np.all((p >= 0) & (p <= np.asarray(SIZE)), axis=1)
    # inside: the nearest face, by brute force over the six planes
    planes = np.concatenate([p, np.asarray(SIZE) - p], axis=1)
    assert np.allclose(d[inside], planes[inside].min(axis=1))
    assert np.all(d[~inside] < 0)


def test_empty_world_field_is_the_gaussian_of_the_face_distance():
    world = _world(True, obstacles=[])
    got = _dense(world)
    g = world.grid
    ijk = np.argwhere(np.ones(g.shape, dtype=bool))
    c = g.voxel_to_world(ijk)
    d = np.minimum(c, np.asarray(SIZE) - c).min(axis=1)
    sigma = safety_field(world, PARAMS, MOTION).sigma_eff_m
    want = PARAMS.amplitude * np.exp(-d * d / (2 * sigma * sigma))
    want[want < PARAMS.cutoff * PARAMS.amplitude] = 0.0
    vals = got.reshape(-1)[g.padded_flat_index(ijk)]
    assert np.max(np.abs(vals - want)) <= 1e-6
    assert vals.min() < 0.01 and vals.max() > 0.9  # the centre, 15 m in, is near 0; the outer voxels near 1
    # without the option the empty world has no field at all
    assert not _dense(_world(False, obstacles=[])).any()


@pytest.mark.parametrize("storage", ["sparse", "dense"])
def test_faces_change_the_field_not_the_occupancy(storage):
    on, off = _world(True, storage), _world(False, storage)
    assert np.array_equal(on.blocked, off.blocked)
    assert len(on.obstacles) == len(off.obstacles) == len(OBSTACLES)
    p = np.array([[0.7, 20.0, 15.0], [24.0, 20.0, 25.0]])
    assert np.array_equal(on.clearance(p), off.clearance(p))  # clearances are to real surfaces only
    f_on, f_off = _dense(on), _dense(off)
    assert np.all(f_on >= f_off - 1e-7)
    assert (f_on - f_off).max() > 0.5


def test_block_field_equals_the_dense_build_and_the_point_evaluation():
    sparse, dense = _world(True, "sparse"), _world(True, "dense")
    ref, _ = build_safety_field(dense, PARAMS, MOTION)
    got = _dense(sparse)
    assert np.array_equal(got, ref)
    g = sparse.grid
    rng = np.random.default_rng(1)
    ijk = rng.integers(0, np.asarray(g.shape), size=(300, 3))
    pts = g.voxel_to_world(ijk)
    exact = safety_at_points(sparse, PARAMS, MOTION, pts)
    assert np.max(np.abs(exact - ref.reshape(-1)[g.padded_flat_index(ijk)])) <= 1e-5


def test_cell_bounds_hold_the_faces_field():
    world = _world(True, "dense")
    ref, _ = build_safety_field(world, PARAMS, MOTION)
    cell = np.array([4.0, 4.0, 3.0])
    shape = np.ceil(np.asarray(SIZE) / cell).astype(int)
    lo, hi = cell_bounds(world, PARAMS, MOTION, world.grid.origin, cell, shape)
    g = world.grid
    ijk = np.argwhere(np.ones(g.shape, dtype=bool))
    vals = ref.reshape(-1)[g.padded_flat_index(ijk)]
    ci = np.minimum((g.voxel_to_world(ijk) // cell).astype(int), shape - 1)
    assert np.all(vals >= lo[tuple(ci.T)] - 1e-5)
    assert np.all(vals <= hi[tuple(ci.T)] + 1e-5)


def test_map_updates_keep_the_faces():
    world = _world(True)
    field = safety_field(world, PARAMS, MOTION)
    field.fill_all()
    new = {"type": "sphere", "center": [40, 32, 22], "radius": 4}
    world.obstacles.append(obstacle_from_spec(new))
    apply_map_change(world, *change_box_of([world.obstacles[-1]]))
    fresh = _world(True, obstacles=[*OBSTACLES, new])
    assert np.array_equal(_dense(world), _dense(fresh))


def _corridor(boundary_field: bool):
    # a wall from y = 30 to the north face leaves a corridor along the south face (y = 0 .. 30)
    d = {"name": "corridor", "world": {"size": [80, 60, 20], "resolution": 1.0, "boundary_field": boundary_field,
                   "obstacles": [{"type": "box", "min": [30, 30, -1], "max": [50, 61, 21]}]},
         "start": [5, 40, 10], "goal": [75, 40, 10], "vehicle": {"safety_margin_m": 0.5}}
    return prepare(scenario_from_dict(d))


def test_the_paper_search_keeps_farther_off_the_face():
    far = {}
    for on in (False, True):
        res, _ = run(_corridor(on), "ft-astar")
        assert res.found
        wp = np.asarray(res.waypoints)
        in_corridor = (wp[:, 0] > 32) & (wp[:, 0] < 48)
        far[on] = float(wp[in_corridor, 1].min())
    # the wall's field drives the greedy search towards the south face (5.5 m off it); with the
    # faces as a source it runs 4 m farther in (9.5 m), still short of the wall's side of the corridor
    assert far[False] < 7.0
    assert far[True] >= far[False] + 3.0
    assert far[True] < 15.0


def test_kinodynamic_lam_is_the_fallbacks_own():
    p = make_planner("improved-ft-astar")
    assert p.kino.lam == 1.0 and p.risk_searcher.lam == 4.0
    assert make_planner("improved-ft-astar", kinodynamic_lam=0.25).kino.lam == 0.25
    with pytest.raises(InputError, match="kinodynamic_lam"):
        make_planner("improved-ft-astar", kinodynamic_fallback=False, kinodynamic_lam=1.0)
    with pytest.raises(InputError, match="kinodynamic_max_time_s"):
        make_planner("improved-ft-astar", kinodynamic_fallback=False, kinodynamic_max_time_s=5.0)
    assert math.isclose(make_planner("improved-ft-astar", lam=2.0).kino.lam, 1.0)


def test_the_generator_writes_the_option_and_keeps_the_geometry():
    from ftastar.experiments.generator import generate, scenario_yaml

    params = {"obstacles": 6, "size": [60.0, 50.0, 30.0], "size_range": [3.0, 8.0], "check": "none"}
    off = generate(params, 3)
    on = generate({**params, "boundary_field": True}, 3)
    assert on.scenario.world.boundary_field and not off.scenario.world.boundary_field
    assert on.scenario.world.obstacles == off.scenario.world.obstacles
    assert np.array_equal(on.scenario.start, off.scenario.start)
    assert on.scenario.name != off.scenario.name  # a different world to plan in: another key
    assert "boundary_field" not in scenario_yaml(off.scenario)  # files of before the option are unchanged
    assert "boundary_field: true" in scenario_yaml(on.scenario)


def test_a_bad_boundary_field_names_the_key():
    d = {"name": "b", "world": {"size": [20, 20, 10], "boundary_field": [1]}, "start": [2, 2, 2], "goal": [15, 15, 5]}
    with pytest.raises(InputError, match=r"world\.boundary_field"):
        scenario_from_dict(d)
