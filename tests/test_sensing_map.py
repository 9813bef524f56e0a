"""The log-odds map (hits, misses, hysteresis, sparse memory) and the sensed-voxel obstacle against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftastar.fields import SafetyFieldParams, safety_field
from ftastar.fields.safety import Motion, build_safety_field, gaussian
from ftastar.sensing import LogOddsMap, Ping, SensedVoxels, Sonar, cast_rays
from ftastar.world.grid import VoxelGrid
from ftastar.world.obstacles import Box, Sphere, rasterize
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.store import build_block_occupancy, dense_from_blocks
from ftastar.world.validity import segment_voxels
from ftastar.world.world import build_world

GRID = VoxelGrid.from_size((40.0, 40.0, 24.0), 1.0)


def _ping(origin, directions, ranges, max_range=30.0):
    d = np.atleast_2d(np.asarray(directions, dtype=np.float64))
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    r = np.asarray(ranges, dtype=np.float64)
    return Ping(np.asarray(origin, dtype=np.float64), d, r, np.isfinite(r), max_range)


# ------------------------------------------------------------------ log-odds
@pytest.mark.parametrize("l_occ", [0.85, 2.0, 3.4])
def test_repeated_hits_make_a_voxel_occupied_after_ceil_l_occ_over_l_hit_pings(l_occ):
    m = LogOddsMap(GRID, l_occ=l_occ)
    ping = _ping([5.5, 20.5, 10.5], [[1.0, 0.0, 0.0]], [10.3])  # echo in voxel (15, 20, 10)
    need = math.ceil(l_occ / 0.85 - 1e-9)
    for n in range(1, need + 1):
        delta = m.integrate(ping)
        if n < need:
            assert delta.empty and len(m.occupied_voxels()) == 0
    assert delta.occupied.tolist() == [[15, 20, 10]] and len(delta.freed) == 0
    np.testing.assert_allclose(delta.lo_m, [15.0, 20.0, 10.0])
    np.testing.assert_allclose(delta.hi_m, [16.0, 21.0, 11.0])
    assert m.occupied_voxels().tolist() == [[15, 20, 10]]
    np.testing.assert_allclose(m.occupied_points_m(), [[15.5, 20.5, 10.5]])
    assert m.integrate(ping).empty  # already occupied: no new transition


def test_misses_clear_a_false_hit_with_hysteresis():
    m = LogOddsMap(GRID)  # l_hit 0.85, l_miss -0.4, l_free 0
    m.integrate(_ping([5.5, 20.5, 10.5], [[1.0, 0.0, 0.0]], [10.3]))
    assert m.occupied_voxels().tolist() == [[15, 20, 10]]
    through = _ping([2.5, 20.5, 10.5], [[1.0, 0.0, 0.0]], [np.inf])  # open water through the voxel
    # 0.85 - 0.4 k < 0 first at k = 3 (0.45 and 0.05 stay occupied: hysteresis below l_occ)
    assert m.integrate(through).empty and m.integrate(through).empty
    delta = m.integrate(through)
    assert delta.freed.tolist() == [[15, 20, 10]] and len(delta.occupied) == 0
    assert len(m.occupied_voxels()) == 0
    assert m.logodds_at([[15, 20, 10]])[0] == pytest.approx(0.85 - 1.2, abs=1e-6)


def test_a_beam_misses_up_to_its_echo_and_leaves_the_rest_unknown():
    m = LogOddsMap(GRID)
    m.integrate(_ping([5.5, 20.5, 10.5], [[1.0, 0.0, 0.0]], [10.3]))
    lo = m.logodds_at([[i, 20, 10] for i in range(5, 25)])
    np.testing.assert_allclose(lo[:10], -0.4)  # voxels 5..14 crossed before the echo
    assert lo[10] == pytest.approx(0.85)  # the echo's voxel
    np.testing.assert_array_equal(lo[11:], 0.0)  # behind the echo: never sensed
    # clamping at l_min
    for _ in range(10):
        m.integrate(_ping([5.5, 20.5, 10.5], [[1.0, 0.0, 0.0]], [np.inf]))
    assert m.logodds_at([[6, 20, 10]])[0] == pytest.approx(-2.0)


def test_dropped_beams_change_nothing():
    m = LogOddsMap(GRID)
    delta = m.integrate(_ping([5.5, 20.5, 10.5], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [np.nan, np.nan]))
    assert delta.empty and m.allocated_blocks == 0
    assert np.all(np.isinf(delta.lo_m)) and np.all(delta.lo_m > 0) and np.all(delta.hi_m < 0)


def test_perfect_pings_mark_only_truth_voxels():
    grid = VoxelGrid.from_size((64.0, 48.0, 32.0), 1.0)
    occ = build_block_occupancy(grid, [Sphere((44.0, 24.0, 16.0), 6.0), Box((30.0, 36.0, 0.0), (60.0, 40.0, 12.0))],
                                0.0)
    truth = dense_from_blocks(occ, grid)[1:-1, 1:-1, 1:-1]
    m = LogOddsMap(grid)
    sonar = Sonar("perfect")
    for x in (10.0, 14.0, 18.0):
        m.integrate(sonar.ping(occ, [x, 24.0, 16.0], 0.0, 0.0))
    vox = m.occupied_voxels()
    assert len(vox) > 50
    assert truth[vox[:, 0], vox[:, 1], vox[:, 2]].all()


def test_a_ping_in_a_400_cubed_world_allocates_only_the_blocks_its_beams_cross():
    grid = VoxelGrid.from_size((400.0, 400.0, 400.0), 1.0)
    occ = build_block_occupancy(grid, [Sphere((260.0, 200.0, 200.0), 20.0)], 0.0)
    sonar = Sonar("fls-default", seed=2)
    m = LogOddsMap(grid)
    p = sonar.ping(occ, [200.0, 200.0, 200.0], 0.0, 0.0)
    m.integrate(p)
    # oracle: blocks of every voxel of each beam's supercover traversal up to its range
    touched = set()
    for d, r in zip(p.directions, p.ranges, strict=True):
        length = p.max_range_m if np.isinf(r) else (0.0 if np.isnan(r) else r)
        if length > 0:
            v = segment_voxels(occ, p.origin, p.origin + (length + 0.5) * d) // 16
            touched.update(map(tuple, v.tolist()))
    nb = m.nblocks
    allocated = {tuple(int(c) for c in np.unravel_index(b, nb)) for b in m.block_ids[: m.allocated_blocks]}
    assert allocated and allocated <= touched
    assert m.allocated_blocks < 0.02 * 25**3  # of the world's 25^3 blocks
    assert m.nbytes < 0.05 * 400**3 * 4  # far below a dense float32 grid
    assert len(m.occupied_voxels()) > 0


# ------------------------------------------------------------------ the sensed-voxel obstacle
def _brute_outside(P, centres, half):
    q = np.maximum(np.abs(P[:, None, :] - centres[None, :, :]) - half, 0.0)
    return np.sqrt((q * q).sum(axis=-1)).min(axis=1)


@pytest.fixture(scope="module")
def cloud():
    """A clump of 60 voxels plus 40 scattered ones, on an anisotropic grid."""
    grid = VoxelGrid((0.0, -4.0, 2.0), (1.0, 0.5, 0.75), (40, 60, 30))
    rng = np.random.default_rng(0)
    clump = np.argwhere(np.ones((5, 4, 3), dtype=bool)) + np.array([12, 20, 10])
    scattered = rng.integers([0, 0, 0], grid.shape, (40, 3))
    return SensedVoxels.from_voxels(grid, np.vstack([clump, scattered, clump[:5]]))


def test_signed_distance_equals_brute_force_over_all_cubes(cloud):
    g = cloud.grid
    rng = np.random.default_rng(1)
    lo, hi = g.origin - 3.0, g.origin + np.asarray(g.shape) * g.resolution + 3.0
    P = np.vstack([rng.uniform(lo, hi, (1500, 3)),  # anywhere
                   rng.uniform([11.0, 5.0, 8.5], [18.0, 8.0, 12.0], (800, 3))])  # in and around the clump
    got = cloud.signed_distance(P[:, 0], P[:, 1], P[:, 2])
    half = 0.5 * g.resolution
    centres = g.origin + (cloud.voxels + 0.5) * g.resolution
    out = _brute_outside(P, centres, half)
    inside = cloud.contains_voxels(np.floor((P - g.origin) / g.resolution).astype(np.int64))
    assert inside.sum() > 50 and (~inside).sum() > 1000
    np.testing.assert_allclose(got[~inside], out[~inside], rtol=0, atol=1e-12)
    # inside: minus the distance to the complement, brute force over every voxel within 3 of the point's
    # (no voxel of the set is more than 2 voxels from a free one)
    own = np.floor((P[inside] - g.origin) / g.resolution).astype(np.int64)
    offs = np.argwhere(np.ones((7, 7, 7), dtype=bool)) - 3
    cand = (own[:, None, :] + offs[None, :, :]).reshape(-1, 3)
    q = np.maximum(np.abs(np.repeat(P[inside], len(offs), axis=0) - (g.origin + (cand + 0.5) * g.resolution)) - half,
                   0.0)
    dist = np.where(cloud.contains_voxels(cand), np.inf, np.sqrt((q * q).sum(axis=1)))
    depth = dist.reshape(len(own), len(offs)).min(axis=1)
    np.testing.assert_allclose(got[inside], -depth, rtol=0, atol=1e-12)
    assert got[inside].min() < -0.3


def test_signed_distance_broadcasts_like_a_primitive(cloud):
    g = cloud.grid
    xs, ys, zs = g.axis_centres(0, 8, 24), g.axis_centres(1, 10, 26), g.axis_centres(2, 4, 20)
    d = cloud.signed_distance(xs[:, None, None], ys[None, :, None], zs[None, None, :])
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    assert d.shape == (16, 16, 16)
    np.testing.assert_array_equal(d, cloud.signed_distance(X.ravel(), Y.ravel(), Z.ravel()).reshape(d.shape))


def test_the_store_and_the_dense_rasterization_take_it_like_any_obstacle(cloud):
    g = cloud.grid
    for inflate in (0.0, 1.3):
        occ = build_block_occupancy(g, [cloud], inflate)
        dense = np.zeros(g.shape, dtype=np.uint8)
        rasterize(g, [cloud], dense, inflate)
        store = dense_from_blocks(occ, g)[1:-1, 1:-1, 1:-1]
        np.testing.assert_array_equal(store, dense)
        # oracle: a voxel is blocked iff its centre is within `inflate` of some cube; the distance from a
        # voxel's centre to the cube of a voxel at integer offset o is |max(|o| res - res / 2, 0)|
        r = np.ceil(inflate / g.resolution + 0.5).astype(int)
        pad = np.zeros(np.asarray(g.shape) + 2 * r, dtype=bool)
        pad[tuple((cloud.voxels + r).T)] = True
        near = np.zeros(g.shape, dtype=bool)
        for o in np.argwhere(np.ones(2 * r + 1, dtype=bool)) - r:
            if np.linalg.norm(np.maximum(np.abs(o) * g.resolution - 0.5 * g.resolution, 0.0)) <= inflate:
                near |= pad[r[0] + o[0]:r[0] + o[0] + g.shape[0], r[1] + o[1]:r[1] + o[1] + g.shape[1],
                            r[2] + o[2]:r[2] + o[2] + g.shape[2]]
        np.testing.assert_array_equal(store.astype(bool), near)
    assert build_block_occupancy(g, [SensedVoxels.from_voxels(g, np.zeros((0, 3)))], 1.0).data.sum() == 0


def test_the_safety_field_of_a_world_with_sensed_voxels():
    sc = scenario_from_dict({"name": "s", "world": {"size": [32, 32, 16], "resolution": 1.0, "obstacles": []},
                             "start": [2, 2, 8], "goal": [30, 30, 8]})
    vox = np.argwhere(np.ones((3, 3, 3), dtype=bool)) + np.array([14, 14, 6])
    params = SafetyFieldParams(sigma_m=2.0, k_v=0, k_a=0, k_tau=0)
    fields = []
    for storage in ("dense", "sparse"):
        w = build_world(sc.world, storage=storage)
        w.obstacles.append(SensedVoxels.from_voxels(w.grid, vox))
        f = safety_field(w, params, Motion(0.0))
        f.fill_all()
        fields.append(f.values)
    ref, _ = build_safety_field(w, params, Motion(0.0))
    np.testing.assert_array_equal(fields[0], fields[1])
    np.testing.assert_array_equal(fields[1], ref)
    # the value at a voxel centre 2.5 m off a face is the Gaussian of that distance
    assert ref[1 + 19, 1 + 15, 1 + 7] == pytest.approx(gaussian(np.array(2.5), 2.0, params.amplitude), rel=1e-6)


def test_empty_and_tiny_sets_describe_themselves():
    g = GRID
    empty = SensedVoxels.from_voxels(g, np.zeros((0, 3), dtype=np.int64))
    assert np.isinf(empty.signed_distance(np.array([1.0]), 2.0, 3.0)).all()
    lo, hi = empty.aabb()
    assert np.array_equal(lo, hi) and empty.volume_m3() == 0.0 and len(empty.mesh()[1]) == 0
    one = SensedVoxels.from_voxels(g, [[3, 4, 5]])
    V, T = one.mesh()
    assert V.shape == (24, 3) and T.shape == (12, 3)
    two = SensedVoxels.from_voxels(g, [[3, 4, 5], [4, 4, 5]])
    assert two.mesh()[1].shape == (20, 3) and two.volume_m3() == 2.0
    np.testing.assert_allclose(two.aabb()[0], [3.0, 4.0, 5.0])
    np.testing.assert_allclose(two.aabb()[1], [5.0, 5.0, 6.0])
    assert two.to_spec()["voxels"] == [[3, 4, 5], [4, 4, 5]] and "2 of" in two.describe()
    assert two.signed_distance(np.array([3.5]), 4.5, 5.5)[0] == pytest.approx(-0.5)
    with pytest.raises(ValueError):
        SensedVoxels.from_voxels(g, [[40, 0, 0]])


def test_sensed_voxels_from_a_map_make_the_sensed_obstacle_visible_to_the_ray_caster():
    grid = VoxelGrid.from_size((48.0, 32.0, 24.0), 1.0)
    truth = build_block_occupancy(grid, [Box((30.0, 10.0, 6.0), (34.0, 22.0, 18.0))], 0.0)
    m = LogOddsMap(grid)
    p = Sonar("perfect").ping(truth, [10.0, 16.0, 12.0], 0.0, 0.0)
    m.integrate(p)
    sensed = build_block_occupancy(grid, [SensedVoxels.from_voxels(grid, m.occupied_voxels())], 0.0)
    again = cast_rays(sensed, p.origin, p.directions, p.max_range_m)
    np.testing.assert_allclose(again[p.hit], p.ranges[p.hit], atol=1e-9)


def test_signed_distance_is_exact_across_many_groups_and_far_away():
    # voxels spread over 300 x 200 x 90 voxels: several groups and cells of the box hierarchy are pruned
    grid = VoxelGrid((-50.0, 10.0, -90.0), (2.0, 1.0, 1.0), (300, 200, 90))
    rng = np.random.default_rng(4)
    vox = np.vstack([rng.integers(0, grid.shape, (400, 3)),
                     np.argwhere(np.ones((9, 2, 6), dtype=bool)) + np.array([150, 70, 40])])
    cloud = SensedVoxels.from_voxels(grid, vox)
    lo, hi = grid.origin - 200.0, grid.origin + np.asarray(grid.shape) * grid.resolution + 200.0
    P = np.vstack([rng.uniform(lo, hi, (1500, 3)), rng.uniform([240.0, 78.0, -52.0], [272.0, 84.0, -42.0], (500, 3))])
    got = cloud.signed_distance(P[:, 0], P[:, 1], P[:, 2])
    want = _brute_outside(P, grid.origin + (cloud.voxels + 0.5) * grid.resolution, 0.5 * grid.resolution)
    outside = got >= 0
    assert outside.sum() > 1500 and (~outside).sum() > 20
    np.testing.assert_allclose(got[outside], want[outside], rtol=0, atol=1e-9)
    assert np.all(want[~outside] == 0.0)


def test_voxels_the_prior_already_blocks_can_be_left_out():
    grid = VoxelGrid.from_size((32.0, 32.0, 16.0), 1.0)
    prior = build_block_occupancy(grid, [Box((10.0, 10.0, 0.0), (14.0, 14.0, 8.0))], 1.0)
    vox = np.array([[11, 11, 4], [14, 11, 4], [20, 20, 8]])  # inside, within the inflation, outside
    assert SensedVoxels.from_voxels(grid, vox, exclude=prior).voxels.tolist() == [[20, 20, 8]]
    assert len(SensedVoxels.from_voxels(grid, vox)) == 3


def test_a_sensed_obstacle_missing_from_the_prior_blocks_the_prior_route():
    from ftastar.world.validity import segment_free

    spec = {"size": [64, 32, 24], "resolution": 1.0, "obstacles": []}
    sc = scenario_from_dict({"name": "p", "world": spec, "start": [2, 16, 12], "goal": [62, 16, 12]})
    prior = build_world(sc.world, vehicle_radius_m=1.0, storage="sparse")
    truth = build_block_occupancy(prior.grid, [Box((36.0, 12.0, 8.0), (40.0, 20.0, 16.0))], 0.0)
    a, b = np.array([2.0, 16.0, 12.0]), np.array([62.0, 16.0, 12.0])
    assert segment_free(prior.occupancy, a, b)
    m = LogOddsMap(prior.grid)
    sonar = Sonar("perfect")  # with range noise the sensed face may lie a voxel nearer (docs/sensors.md)
    for x in (4.0, 8.0, 12.0):
        m.integrate(sonar.ping(truth, [x, 16.0, 12.0], 0.0, 0.0))
    prior.obstacles.append(SensedVoxels.from_voxels(prior.grid, m.occupied_voxels(), exclude=prior.occupancy))
    updated = build_block_occupancy(prior.grid, prior.obstacles, prior.inflation_m)
    assert not segment_free(updated, a, b)
    # the clearance now sees the sensed face (x = 36 m)
    assert prior.clearance(np.array([[30.0, 16.0, 12.0]]))[0] == pytest.approx(6.0, abs=1e-9)
