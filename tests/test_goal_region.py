"""Goal regions: geometry against brute force, the kernel's goal sets against a Dijkstra oracle,
point goals unchanged, and plans and flights that end inside the region."""

import numpy as np
import pytest
from matplotlib.path import Path as MplPath
from scipy.sparse.csgraph import dijkstra

from conftest import grid_graph
from ftastar.search import COST_RISK, HEUR_ZERO, CostModel, GridSearchSpace
from ftastar.world.goal_region import (
    GoalRegion,
    GoalVoxels,
    points_in_polygon,
    polygon_boundary_distance,
    polygon_problem,
)
from ftastar.world.grid import VoxelGrid

POLY = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [2.0, 1.2], [0.0, 3.0]])  # non-convex (a notch)
REGIONS = {
    "sphere": GoalRegion.sphere([1.0, 2.0, -1.0], 1.5),
    "box": GoalRegion.box([0.0, -1.0, 0.5], [2.0, 1.5, 2.0]),
    "prism": GoalRegion.prism(POLY, -1.0, 0.5),
}


def _dense_inside(region, step):
    lo, hi = region.aabb()
    axes = [np.arange(lo[a], hi[a] + step / 2, step) for a in range(3)]
    P = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    if region.kind == "sphere":
        keep = np.linalg.norm(P - region.centre, axis=1) <= region.radius_m
    elif region.kind == "box":
        keep = np.ones(len(P), bool)
    else:  # an independent point-in-polygon (matplotlib), boundary samples included
        keep = MplPath(POLY).contains_points(P[:, :2], radius=1e-9) | MplPath(POLY).contains_points(P[:, :2],
                                                                                                   radius=-1e-9)
    return P[keep]


@pytest.mark.parametrize("kind", list(REGIONS))
def test_contains_and_distance_match_brute_force(kind):
    region = REGIONS[kind]
    rng = np.random.default_rng(3)
    lo, hi = region.aabb()
    Q = rng.uniform(lo - 3.0, hi + 3.0, size=(60, 3))
    step = 0.05
    dense = _dense_inside(region, step)
    d_brute = np.sqrt(((Q[:, None, :] - dense[None]) ** 2).sum(-1)).min(1)
    d = region.distance(Q)
    inside = region.contains(Q)
    # the dense sample is inside the region: its distances are >= the exact one and within a sample step
    assert np.all(d <= d_brute + 1e-9)
    assert np.all(d_brute - d <= step * np.sqrt(3) + 1e-9)
    assert np.all(d[inside] == 0.0) and np.all(d[~inside] > 0.0)
    if kind == "prism":
        in_xy = MplPath(POLY).contains_points(Q[:, :2])
        in_z = (Q[:, 2] >= -1.0) & (Q[:, 2] <= 0.5)
        assert np.array_equal(inside, in_xy & in_z)


def test_polygon_helpers_against_independent_checks():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 5, size=(500, 2))
    assert np.array_equal(points_in_polygon(pts, POLY), MplPath(POLY).contains_points(pts))
    edges = np.vstack([np.linspace(POLY[i], POLY[(i + 1) % len(POLY)], 2001) for i in range(len(POLY))])
    brute = np.sqrt(((pts[:, None] - edges[None]) ** 2).sum(-1)).min(1)
    assert np.allclose(polygon_boundary_distance(pts, POLY), brute, atol=3e-3)
    assert polygon_problem(POLY) is None
    assert "self-intersecting" in polygon_problem(np.array([[0, 0], [2, 2], [2, 0], [0, 2]]))
    assert "at least 3" in polygon_problem(np.array([[0, 0], [1, 1]]))
    assert "zero area" in polygon_problem(np.array([[0, 0], [1, 1], [2, 2]]))


@pytest.mark.parametrize("kind", list(REGIONS))
def test_voxel_mask_is_the_voxels_whose_centre_is_inside(kind):
    region = REGIONS[kind]
    g = VoxelGrid((-3.0, -3.0, -3.0), (0.5, 0.5, 0.5), (20, 20, 14))
    lo, hi = region.voxel_box(g)
    mask = region.voxel_mask(g, lo, hi)
    every = np.argwhere(np.ones(g.shape, bool))
    inside_all = region.contains(g.voxel_to_world(every))
    expected = np.zeros(g.shape, bool)
    expected[tuple(every[inside_all].T)] = True
    got = np.zeros(g.shape, bool)
    got[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = mask
    assert got.any() and np.array_equal(got, expected)


def _space(blocked, res=(1.0, 1.0, 1.0)):
    g = VoxelGrid((0, 0, 0), res, blocked.shape)
    b = g.new_padded(np.uint8, 0, border=1)
    VoxelGrid.interior(b)[:] = blocked
    return g, GridSearchSpace(g, b)


def _goal_set(g, region, blocked):
    lo, hi = region.voxel_box(g)
    mask = region.voxel_mask(g, lo, hi) & ~blocked[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    return GoalVoxels(lo, mask)


@pytest.mark.parametrize("seed", range(4))
def test_region_search_cost_is_the_min_over_region_voxels_of_the_point_cost(seed):
    rng = np.random.default_rng(seed)
    shape = (14, 12, 10)
    res = (1.0, 1.0, 1.0) if seed % 2 == 0 else (1.0, 1.5, 0.5)
    blocked = rng.random(shape) < 0.25
    g, space = _space(blocked, res)
    graph = grid_graph(blocked, res)
    field = rng.random(shape).astype(np.float32)
    padded = g.new_padded(np.float32, 0)
    VoxelGrid.interior(padded)[:] = field
    lam = 2.0
    risk_graph = grid_graph(blocked, res, node_cost=field.astype(np.float64), lam=lam)
    hi_m = np.asarray(shape) * res
    regions = [GoalRegion.sphere(hi_m * [0.75, 0.7, 0.6], 2.6), GoalRegion.box(hi_m * 0.6, hi_m * 0.9),
               GoalRegion.prism(np.array([[8.0, 1.0], [13.0, 2.0], [12.0, 9.0], [10.0, 4.0]]) * [1, res[1]],
                                0.3 * hi_m[2], 0.7 * hi_m[2])]
    free = np.argwhere(~blocked)
    for region in regions:
        gs = _goal_set(g, region, blocked)
        targets = np.ravel_multi_index(tuple(gs.voxels().T), shape)
        for _ in range(3):
            s = free[rng.integers(len(free))]
            for graph_, cost in ((graph, None), (risk_graph, CostModel(mode=COST_RISK, node_cost=padded,
                                                                         params=np.array([lam])))):
                dist = dijkstra(graph_, indices=np.ravel_multi_index(s, shape))[targets]
                out = space.search(s, None, cost, goal_set=gs)
                if np.isinf(dist.min()):
                    assert out.status == "no_path"
                    continue
                assert out.status == "found"
                tol = 1e-9 if cost is None else 1e-5  # float32 field vs float64 oracle weights
                assert out.cost == pytest.approx(dist.min(), rel=tol, abs=tol)
                end = out.voxels[-1]
                assert gs.mask[tuple(end - gs.lo)] and (out.voxels[0] == s).all()
                # the reached voxel itself is one of the cheapest
                assert dist[np.flatnonzero(targets == np.ravel_multi_index(tuple(end), shape))[0]] == \
                    pytest.approx(dist.min(), rel=tol, abs=tol)
        # Dijkstra mode agrees with A* on the region (the box heuristic is admissible)
        s = free[0]
        a, d0 = space.search(s, None, goal_set=gs), space.search(s, None, CostModel(heuristic=HEUR_ZERO), goal_set=gs)
        assert a.status == d0.status
        if a.status == "found":
            assert a.cost == pytest.approx(d0.cost, rel=1e-9) and a.expanded <= d0.expanded


def test_one_voxel_goal_set_is_the_point_search():
    rng = np.random.default_rng(11)
    blocked = rng.random((12, 11, 9)) < 0.2
    _g, space = _space(blocked)
    free = np.argwhere(~blocked)
    for _ in range(10):
        s, t = free[rng.integers(len(free), size=2)]
        a = space.search(s, t)
        b = space.search(s, None, goal_set=GoalVoxels(t, np.ones((1, 1, 1), bool)))
        assert (a.status, a.cost, a.expanded) == (b.status, b.cost, b.expanded)
        assert np.array_equal(a.voxels, b.voxels)


def test_a_latlon_polygon_is_projected_with_the_terrain_frame():
    from ftastar.world.goal_region import GoalRegionSpec, goal_voxels, region_from_spec
    from ftastar.world.scenario import load_scenario
    from ftastar.world.world import build_world

    sc = load_scenario("juan-de-fuca")
    w = build_world(sc.world, 0.5, 1.0, conservative=True, base_dir=None)
    ll = [[48.33, -123.36], [48.33, -123.24], [48.40, -123.24], [48.40, -123.36]]
    region = region_from_spec(GoalRegionSpec(type="polygon", latlon=ll, depth=(30.0, 60.0)), w)
    x, y = w.terrain.bathy.from_latlon(np.array([v[0] for v in ll]), np.array([v[1] for v in ll]))
    assert np.allclose(region.polygon_xy, np.column_stack([x, y]))
    assert (region.lo_m[2], region.hi_m[2]) == (-60.0, -30.0)  # depth positive down -> z up
    gx, gy = w.terrain.bathy.from_latlon(np.array([48.36]), np.array([-123.30]))
    assert region.contains(np.array([gx[0], gy[0], -40.0]))[0]
    assert not region.contains(np.array([gx[0], gy[0], -20.0]))[0]
    assert np.allclose(np.asarray(region.to_spec()["latlon"], float), ll) and region.to_spec()["depth"] == (30.0, 60.0)
    gv = goal_voxels(w, region)
    assert gv.count > 0 and region.contains(w.grid.voxel_to_world(gv.voxels())).all()
