"""Sensed surfaces at the mean echo points (SensedEchoes, D23 (7)): distances against scipy's KD-tree, the
window test against the distances bit for bit, map updates against a fresh build, and the surface itself
against a wall the sonar looks at."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ftastar.fields import Motion, SafetyFieldParams, safety_field
from ftastar.sensing import LogOddsMap, Ping, SensedEchoes, SensedVoxels, Sonar, SonarSpec
from ftastar.world.grid import VoxelGrid
from ftastar.world.obstacles import Box, rasterize
from ftastar.world.scenario import WorldSpec
from ftastar.world.store import build_block_occupancy, dense_field_from_blocks, dense_from_blocks
from ftastar.world.update import apply_map_change
from ftastar.world.world import build_world

GRID = VoxelGrid.from_size((40.0, 36.0, 20.0), 1.0)


def _random_echoes(n: int, seed: int, grid: VoxelGrid = GRID, pad: float = 0.2) -> SensedEchoes:
    rng = np.random.default_rng(seed)
    v = rng.integers(0, grid.shape, size=(n, 3))
    return SensedEchoes(grid, v, grid.origin + (v + rng.random((n, 3))) * grid.resolution, pad)


def _centres(grid: VoxelGrid) -> np.ndarray:
    return np.stack(np.meshgrid(*(grid.axis_centres(a) for a in range(3)), indexing="ij"), axis=-1)


def test_echo_means_are_the_mean_of_the_echoes_in_each_voxel():
    m = LogOddsMap(GRID)
    o = np.array([5.5, 20.5, 10.5])
    for r in (10.1, 10.3, 10.45):  # three echoes in voxel (15, 20, 10)
        m.integrate(Ping(o, np.array([[1.0, 0.0, 0.0]]), np.array([r]), np.array([True]), 30.0))
    m.integrate(Ping(o, np.array([[0.0, 1.0, 0.0]]), np.array([4.2]), np.array([True]), 30.0))  # (5, 24, 10)
    got = m.echo_means_m([[15, 20, 10], [5, 24, 10], [3, 3, 3]])
    np.testing.assert_allclose(got[0], [5.5 + (10.1 + 10.3 + 10.45) / 3, 20.5, 10.5], atol=1e-12)
    np.testing.assert_allclose(got[1], [5.5, 24.7, 10.5], atol=1e-12)
    assert np.isnan(got[2]).all()  # no echo there


@pytest.mark.parametrize("n,pad", [(1, 0.0), (37, 0.2), (900, 0.35)])
def test_signed_distance_is_the_nearest_point_minus_the_pad(n, pad):
    ob = _random_echoes(n, n, pad=pad)
    rng = np.random.default_rng(1)
    P = np.concatenate([rng.uniform(-10.0, 50.0, size=(3000, 3)), ob.points_m + 1e-3])  # far, near and on
    want = cKDTree(ob.points_m).query(P)[0] - pad
    got = ob.signed_distance(P[:, 0], P[:, 1], P[:, 2])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    lo, hi = ob.aabb()
    np.testing.assert_allclose(lo, ob.points_m.min(axis=0) - pad)
    np.testing.assert_allclose(hi, ob.points_m.max(axis=0) + pad)


def test_an_empty_set_is_infinitely_far():
    ob = SensedEchoes(GRID, np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3)), 0.2)
    assert np.isinf(ob.signed_distance(np.array([1.0]), 2.0, 3.0)).all()
    assert not ob.within_window((0, 0, 0), (8, 8, 8), 3.0).any()
    assert build_block_occupancy(GRID, [ob], 2.0).data.sum() == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_window_test_matches_the_distances_bit_for_bit(seed):
    ob = _random_echoes(60, 10 + seed)
    C = _centres(GRID)
    rng = np.random.default_rng(seed)
    for _ in range(4):
        lo = rng.integers(0, np.asarray(GRID.shape) - 1)
        hi = np.minimum(lo + rng.integers(1, 30, size=3), GRID.shape)
        dist = float(rng.uniform(0.0, 4.0))
        c = C[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        want = ob.signed_distance(c[..., 0], c[..., 1], c[..., 2]) <= dist
        assert np.array_equal(ob.within_window(lo, hi, dist), want)


def test_the_store_and_the_dense_rasterization_block_the_centres_near_a_point():
    ob = _random_echoes(80, 5, pad=0.3)
    C = _centres(GRID).reshape(-1, 3)
    for inflate in (0.0, 1.7, 2.9):
        near = (cKDTree(ob.points_m).query(C)[0] - 0.3 <= inflate).reshape(GRID.shape)
        store = dense_from_blocks(build_block_occupancy(GRID, [ob], inflate), GRID)[1:-1, 1:-1, 1:-1]
        dense = np.zeros(GRID.shape, dtype=np.uint8)
        rasterize(GRID, [ob], dense, inflate)
        np.testing.assert_array_equal(store.astype(bool), near)
        np.testing.assert_array_equal(dense.astype(bool), near)


@pytest.mark.parametrize("storage", ["sparse", "dense"])
def test_map_updates_with_a_growing_echo_set_equal_a_fresh_build(storage):
    spec = WorldSpec(size=(48, 40, 32), resolution=1.0, obstacles=[{"type": "sphere", "center": [12, 12, 12],
                                                                    "radius": 5}], storage=storage)
    motion = Motion(1.0, 0.5, (10.0, 0.0, 0.0))
    params = SafetyFieldParams(sigma_m=2.0)
    world = build_world(spec, 0.5, 1.0, True, storage=storage)
    field = safety_field(world, params, motion)
    field.fill_all()
    grid = world.grid
    world.obstacles.append(SensedEchoes(grid, np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3)), 0.2))
    rng = np.random.default_rng(3)
    v = np.zeros((0, 3), dtype=np.int64)
    for step in range(3):
        v = np.concatenate([v, rng.integers([20, 10, 8], [40, 30, 24], size=(15, 3))])
        old = world.obstacles[-1]
        # the mean points move as echoes accumulate: every point of the set may change
        world.obstacles[-1] = new = SensedEchoes(grid, v, grid.origin + (v + 0.5 + 0.4 * np.sin(v + step)), 0.2)
        lo, hi = new.aabb()
        if len(old):
            lo, hi = np.minimum(lo, old.aabb()[0]), np.maximum(hi, old.aabb()[1])
        apply_map_change(world, lo, hi)
        oracle = dense_from_blocks(build_block_occupancy(grid, world.obstacles, world.inflation_m), grid)
        assert np.array_equal(world.blocked, oracle), step
        fresh = build_world(spec, 0.5, 1.0, True, storage=storage)
        fresh.obstacles.append(new)
        apply_map_change(fresh, new.aabb()[0], new.aabb()[1])
        assert np.array_equal(fresh.blocked, oracle), step
        ff = safety_field(fresh, params, motion)
        ff.fill_all()
        field.fill_all()
        np.testing.assert_array_equal(dense_field_from_blocks(world.occupancy, grid, field.view()),
                                      dense_field_from_blocks(fresh.occupancy, grid, ff.view()))


def test_the_echo_surface_of_a_wall_lies_on_it_where_the_cubes_stand_in_front():
    grid = VoxelGrid.from_size((48.0, 40.0, 24.0), 1.0)
    wall = Box((30.3, 0.0, 0.0), (40.0, 40.0, 24.0))  # its raw voxels start at x = 30 (centres 30.5 .. inside)
    truth = build_block_occupancy(grid, [wall], 0.0)
    sonar = Sonar(SonarSpec(range_noise_m=0.1, dropout=0.0, min_range_m=0.0), seed=4)
    m = LogOddsMap(grid)
    for x in np.arange(8.0, 20.0, 0.5):
        m.integrate(sonar.ping(truth, [x, 20.0, 12.0], 0.0, 0.0))
    vox = m.occupied_voxels()
    cubes = SensedVoxels.from_voxels(grid, vox)
    echoes = SensedEchoes.from_map(m, 0.2)
    assert len(echoes) == len(cubes) > 40
    # range noise 0.1 m: half the echoes of the face at x = 30 fall short, into the free voxel in front
    assert cubes.voxels[:, 0].min() == 29
    assert echoes.points_m[:, 0].min() > 30.0 - 0.5  # mean echoes stay within a few sigma of the face
    p = np.array([25.0, 20.0, 12.0])
    d_cubes = float(cubes.signed_distance(*p))
    d_echoes = float(echoes.signed_distance(*p))
    assert d_cubes == pytest.approx(4.0, abs=1e-9)  # the cube face at x = 29
    assert 4.3 < d_echoes + 0.2 <= 5.0 + 0.1  # ~5 m to the face at x = 30
