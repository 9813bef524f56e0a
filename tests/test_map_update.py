"""Map updates per block: after any sequence of obstacle changes the world equals a fresh build (bit for bit)."""

import numpy as np
import pytest

from ftastar.fields import Motion, SafetyFieldParams, safety_field
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.scenario import WorldSpec
from ftastar.world.store import dense_field_from_blocks
from ftastar.world.update import apply_map_change, change_box_of
from ftastar.world.world import build_world

BASE = [{"type": "sphere", "center": [20, 22, 18], "radius": 6},
        {"type": "box", "min": [40, 30, 30], "max": [50, 44, 40]}]
ADDED = [{"type": "sphere", "center": [33, 33, 33], "radius": 5},
         {"type": "box", "min": [2, 2, 2], "max": [9, 12, 7]},  # at the world's edge: blocks with outside voxels
         {"type": "cylinder", "center": [55, 50], "radius": 4, "z_min": 10, "z_max": 30},
         {"type": "ellipsoid", "center": [10, 50, 50], "radii": [4, 6, 5]}]
SIZE = (60, 58, 62)
MOTION = Motion(1.0, 0.5, (10.0, 0.0, 0.0))


def _world(obstacles, storage):
    return build_world(WorldSpec(size=SIZE, resolution=1.0, obstacles=obstacles, storage=storage), 0.5, 1.0, True,
                       storage=storage)


def _field_dense(world, f):
    f.fill_all()
    return dense_field_from_blocks(world.occupancy, world.grid, f.view())


@pytest.mark.parametrize("storage", ["sparse", "dense"])
@pytest.mark.parametrize("params", [SafetyFieldParams(sigma_m=2.0), SafetyFieldParams(sigma_m=2.0, form="centre",
                                                                                     combine="max")],
                         ids=["surface-sum", "centre-max"])
def test_updates_equal_a_fresh_build(storage, params):
    world = _world(BASE, storage)
    field = safety_field(world, params, MOTION)
    field.fill_all()
    specs = list(BASE)
    steps = [("add", a) for a in ADDED] + [("remove", 0), ("move", 0)]
    for kind, arg in steps:
        if kind == "add":
            changed = [obstacle_from_spec(arg)]
            world.obstacles.append(changed[0])
            specs.append(arg)
        elif kind == "remove":
            changed = [world.obstacles.pop(arg)]
            specs.pop(arg)
        else:  # move: replace an obstacle by a shifted copy (old and new place both change)
            moved = dict(specs[arg], min=[38, 28, 20], max=[47, 40, 28])
            changed = [world.obstacles[arg], obstacle_from_spec(moved)]
            world.obstacles[arg] = changed[1]
            specs[arg] = moved
        change = apply_map_change(world, *change_box_of(changed))
        assert change.blocks_rebuilt >= 1 and change.field_blocks_reset >= 1
        fresh = _world(specs, storage)
        assert np.array_equal(world.blocked, fresh.blocked), (kind, arg)
        if storage == "dense":
            assert np.array_equal(world.blocked_raw, fresh.blocked_raw)
        assert safety_field(world, params, MOTION) is field  # the cached field is updated, not replaced
        assert np.array_equal(_field_dense(world, field), _field_dense(fresh, safety_field(fresh, params, MOTION)))


def test_update_touches_only_the_blocks_near_the_change():
    world = _world(BASE, "sparse")
    n_blocks = int(np.prod(world.occupancy.nblocks))
    ob = obstacle_from_spec({"type": "sphere", "center": [30, 30, 30], "radius": 2})
    world.obstacles.append(ob)
    change = apply_map_change(world, *change_box_of([ob]))
    assert change.blocks_rebuilt <= 8 < n_blocks
    reach = world.inflation_m + world.grid.voxel_half_diagonal_m + 1.5  # the growth, plus the voxel rounding
    assert np.all(change.occ_lo_vox >= 28 - reach) and np.all(change.occ_hi_vox <= 32 + reach)


def test_search_spaces_see_the_new_occupancy():
    from ftastar.search import space_for

    world = _world([], "sparse")
    sp = space_for(world)
    before = sp.search([5, 30, 30], [55, 30, 30])
    ob = obstacle_from_spec({"type": "box", "min": [28, 0, 0], "max": [32, 58, 62]})  # a wall: no way through
    world.obstacles.append(ob)
    apply_map_change(world, *change_box_of([ob]))
    assert space_for(world) is sp and sp.occupancy is world.occupancy
    assert before.status == "found" and sp.search([5, 30, 30], [55, 30, 30]).status == "no_path"
