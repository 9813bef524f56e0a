"""The A* kernel against independent oracles: scipy Dijkstra on small grids, MovingAI optima."""

import itertools

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from conftest import grid_graph, voxel3d
from ftastar.search import HEUR_ZERO, CostModel, GridSearchSpace
from ftastar.search.kernel import move_tables
from ftastar.world.grid import VoxelGrid


def make_space(blocked, res=(1.0, 1.0, 1.0), connectivity=26):
    g = VoxelGrid((0, 0, 0), res, blocked.shape)
    b = g.new_padded(np.uint8, 0, border=1)
    VoxelGrid.interior(b)[:] = blocked
    return g, GridSearchSpace(g, b, connectivity)


def legal_move(blocked, a, b):
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    if np.any(np.abs(np.asarray(a) - b) > 1):
        return False
    return not blocked[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1].any()


@pytest.mark.parametrize("connectivity", [26, 18, 6])
@pytest.mark.parametrize("seed", range(4))
def test_astar_equals_dijkstra_on_random_grids(seed, connectivity):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(6, 14, size=3))
    res = (1.0, 1.0, 1.0) if seed % 2 == 0 else (1.0, 1.5, 0.5)  # anisotropic voxels too
    blocked = rng.random(shape) < 0.3
    _g, space = make_space(blocked, res, connectivity)
    graph = grid_graph(blocked, res, connectivity)
    free = np.argwhere(~blocked)
    for _ in range(12):
        s, t = free[rng.integers(len(free), size=2)]
        dist = dijkstra(graph, indices=np.ravel_multi_index(s, shape))[np.ravel_multi_index(t, shape)]
        out = space.search(s, t)
        if np.isinf(dist):
            assert out.status == "no_path"
            continue
        assert out.status == "found"
        assert out.cost == pytest.approx(dist, rel=1e-9, abs=1e-9)
        # the returned path is legal and its length is the reported cost
        vox = out.voxels
        assert (vox[0] == s).all() and (vox[-1] == t).all()
        steps = np.diff(vox, axis=0)
        assert all(legal_move(blocked, a, b) for a, b in itertools.pairwise(vox))
        assert np.sqrt(((steps * res) ** 2).sum(1)).sum() == pytest.approx(dist, rel=1e-9)
        # Dijkstra mode of the same kernel agrees, with at least as many expansions
        out0 = space.search(s, t, CostModel(heuristic=HEUR_ZERO))
        assert out0.cost == pytest.approx(dist, rel=1e-9)
        assert out0.expanded >= out.expanded


def test_risk_cost_equals_dijkstra_with_same_weights():
    from ftastar.search import COST_RISK

    rng = np.random.default_rng(7)
    shape = (10, 9, 8)
    blocked = rng.random(shape) < 0.25
    field = rng.random(shape).astype(np.float32)
    g, space = make_space(blocked)
    padded = g.new_padded(np.float32, 0)
    VoxelGrid.interior(padded)[:] = field
    lam = 3.0
    graph = grid_graph(blocked, node_cost=field.astype(np.float64), lam=lam)
    free = np.argwhere(~blocked)
    for _ in range(15):
        s, t = free[rng.integers(len(free), size=2)]
        dist = dijkstra(graph, indices=np.ravel_multi_index(s, shape))[np.ravel_multi_index(t, shape)]
        out = space.search(s, t, CostModel(mode=COST_RISK, node_cost=padded, params=np.array([lam])))
        if np.isinf(dist):
            assert out.status == "no_path"
        else:
            # float32 field vs float64 oracle weights
            assert out.cost == pytest.approx(dist, rel=1e-6)


def test_weighted_astar_is_bounded_suboptimal():
    rng = np.random.default_rng(3)
    blocked = rng.random((20, 20, 20)) < 0.3
    _g, space = make_space(blocked)
    free = np.argwhere(~blocked)
    for _ in range(10):
        s, t = free[rng.integers(len(free), size=2)]
        opt = space.search(s, t)
        w = space.search(s, t, CostModel(heuristic_weight=2.0))
        assert opt.status == w.status
        if opt.status == "found":
            assert opt.cost - 1e-9 <= w.cost <= 2.0 * opt.cost + 1e-9


def test_unreachable_goal_is_no_path_after_exhausting_search():
    blocked = np.zeros((9, 9, 9), bool)
    blocked[4, :, :] = True  # a wall splits the world
    _g, space = make_space(blocked)
    out = space.search((0, 0, 0), (8, 8, 8))
    assert out.status == "no_path" and np.isinf(out.cost)
    assert out.expanded == 4 * 9 * 9  # every reachable voxel was expanded


def test_corner_cutting_is_forbidden():
    blocked = np.zeros((3, 3, 1), bool)
    blocked[1, 0, 0] = True  # diagonal (0,0)->(1,1) would cut this corner
    _g, space = make_space(blocked)
    out = space.search((0, 0, 0), (1, 1, 0))
    assert out.cost == pytest.approx(2.0)  # two axis moves instead of one sqrt(2)


def test_buffers_are_reused_across_queries():
    rng = np.random.default_rng(11)
    blocked = rng.random((15, 15, 15)) < 0.2
    blocked[0, 0, 0] = blocked[14, 14, 14] = blocked[7, 0, 3] = False
    _g, space = make_space(blocked)
    a = space.search((0, 0, 0), (14, 14, 14))
    buf = space._g
    space.search((7, 0, 3), (0, 0, 0))
    b = space.search((0, 0, 0), (14, 14, 14))
    assert space._g is buf
    assert a.cost == b.cost and a.expanded == b.expanded and (a.voxels == b.voxels).all()


def test_move_tables():
    offs, deltas, lens, masks, _nbr = move_tables((5, 5, 5), (1, 1, 1), 26)
    assert len(offs) == 26
    assert sorted(set(np.round(lens, 6))) == [1.0, round(np.sqrt(2), 6), round(np.sqrt(3), 6)]
    # bounding box sizes 2, 4, 8 voxels => 1, 3, 7 bits besides the source
    n_axes = np.abs(deltas).sum(1)
    bits = np.array([bin(m).count("1") for m in masks])
    assert (bits[n_axes == 1] == 1).all() and (bits[n_axes == 2] == 3).all() and (bits[n_axes == 3] == 7).all()


def test_segment_free_matches_dense_sampling():
    rng = np.random.default_rng(5)
    blocked = rng.random((12, 12, 12)) < 0.08
    _g, space = make_space(blocked)
    for _ in range(300):
        p, q = rng.uniform(0.01, 11.99, size=(2, 3))
        t = np.linspace(0, 1, 4000)[:, None]
        pts = p + t * (q - p)
        hit = blocked[tuple(np.floor(pts).astype(int).T)].any()
        free = space.segment_free(p, q)
        # exact traversal is never more permissive than dense sampling
        if hit:
            assert not free
    # axis-aligned and exact-corner cases
    blocked = np.zeros((3, 3, 3), bool)
    blocked[1, 0, 0] = True
    _g, space = make_space(blocked)
    assert not space.segment_free((0.5, 0.5, 0.5), (1.5, 1.5, 0.5))  # through the corner of the blocked voxel
    assert space.segment_free((0.5, 1.5, 0.5), (2.5, 1.5, 0.5))
    assert not space.segment_free((0.5, 0.5, 0.5), (3.5, 0.5, 0.5))  # leaves the grid


@pytest.mark.parametrize("name,stride,limit", [("Simple", 40, 250), ("Complex", 100, 100)])
def test_voxelbench_matches_published_optima(name, stride, limit):
    from ftastar.experiments.voxelbench import run_voxelbench

    m, s = voxel3d(name)
    res = run_voxelbench(str(m), str(s), limit=limit, stride=stride)
    assert res["summary"]["scenarios"] == limit
    bad = [r for r in res["scenarios"] if not r["match"]]
    assert bad == []


# ------------------------------------------------------------------ world.validity and eq. 27
def _box_hits_segment(p, q, lo, hi, tol=1e-9):
    """Slab test: does the closed segment p->q meet the closed box [lo, hi]?"""
    t0, t1 = 0.0, 1.0
    d = q - p
    for a in range(3):
        if abs(d[a]) < 1e-15:
            if p[a] < lo[a] - tol or p[a] > hi[a] + tol:
                return False
            continue
        ta, tb = sorted(((lo[a] - tol - p[a]) / d[a], (hi[a] + tol - p[a]) / d[a]))
        t0, t1 = max(t0, ta), min(t1, tb)
    return t0 <= t1


def _dense_voxels(p, q, res, step_vox=1e-3):
    n = int(np.ceil(np.abs((q - p) / res).max() / step_vox)) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.unique(np.floor((p + t * (q - p)) / res).astype(np.int64), axis=0)


def _old_sampled_max(field3, p, q, res, step):
    """The pre-fix eq. 27 reading: the field at samples every ``step`` metres (kept as the counter-example)."""
    n = max(1, int(np.ceil(np.linalg.norm(q - p) / step)))
    t = (np.arange(n + 1) / n)[:, None]
    ijk = np.floor((p + t * (q - p)) / res).astype(np.int64)
    return float(field3[tuple(ijk.T)].max())


@pytest.mark.parametrize("res", [(1.0, 1.0, 1.0), (1.0, 1.5, 0.5)])
def test_segment_voxels_are_the_exact_traversed_set(res):
    """The traversal = every voxel dense sampling (1e-3 voxel) finds, plus only voxels the segment really touches."""
    from ftastar.world.validity import make_occupancy, segment_voxels

    res = np.asarray(res)
    g = VoxelGrid((0, 0, 0), res, (10, 10, 10))
    occ = make_occupancy(g, g.new_padded(np.uint8, 0, border=1))
    rng = np.random.default_rng(11)
    for _ in range(60):
        p, q = rng.uniform(0.01, 9.99, size=(2, 3)) * res
        trav = {tuple(v) for v in segment_voxels(occ, p, q)}
        dense = {tuple(v) for v in _dense_voxels(p, q, res)}
        assert dense <= trav
        for v in trav - dense:  # only voxels clipped by less than the sampling step
            lo = np.asarray(v) * res
            assert _box_hits_segment(p, q, lo, lo + res)


@pytest.mark.parametrize("storage", ["dense", "sparse"])
def test_segment_max_is_the_max_over_traversed_voxels_and_the_old_sampler_under_reads(storage):
    """Eq. 27 reads the exact maximum; sampling every 0.5 voxel misses clipped peak voxels."""
    from ftastar.world.store import blocks_of_dense, build_block_occupancy
    from ftastar.world.validity import dense_field_view, make_occupancy, segment_max

    n = 24
    g = VoxelGrid((0, 0, 0), (1, 1, 1), (n, n, n))
    if storage == "dense":
        occ = make_occupancy(g, g.new_padded(np.uint8, 0, border=1))
    else:
        occ = build_block_occupancy(g, [], 0.0, edge=8)
    rng = np.random.default_rng(3)
    # a unit safety-like field: Gaussian bumps of sigma' = 5 voxels around random centres
    c = np.stack(np.meshgrid(*[np.arange(n) + 0.5] * 3, indexing="ij"), -1)
    centres = rng.uniform(0, n, size=(6, 3))
    field3 = np.exp(-((c[..., None, :] - centres) ** 2).sum(-1) / (2 * 5.0**2)).max(-1).astype(np.float32)
    padded = g.new_padded(np.float32, 0, border=1)
    VoxelGrid.interior(padded)[:] = field3
    flat = dense_field_view(padded) if storage == "dense" else blocks_of_dense(occ, g, padded)
    under = 0
    trials = 150
    for _ in range(trials):
        p, q = rng.uniform(0.01, n - 0.01, size=(2, 3))
        brute = float(field3[tuple(_dense_voxels(p, q, np.ones(3)).T)].max())
        exact = float(segment_max(flat, occ, p, q))
        assert exact >= brute  # every densely sampled voxel is traversed
        assert exact - brute < 1e-3  # and nothing far from the segment is (corner clips only)
        old = _old_sampled_max(field3, p, q, np.ones(3), 0.5)
        under += old < brute - 1e-6  # the old reading fails the assertion above
    assert under >= trials // 20, under


def test_prune_rejects_a_shortcut_that_clips_a_high_potential_voxel():
    """A shortcut grazing one high-field voxel corner (missed by 0.5-voxel samples) is not taken."""
    from types import SimpleNamespace

    from ftastar.path.prune import prune_waypoints
    from ftastar.world.validity import make_occupancy

    g = VoxelGrid((0, 0, 0), (1, 1, 1), (8, 8, 3))
    world = SimpleNamespace(occupancy=make_occupancy(g, g.new_padded(np.uint8, 0, border=1)))
    field = g.new_padded(np.float32, 0, border=1)
    VoxelGrid.interior(field)[4, 3, 1] = 1.0  # one hot voxel [4,5) x [3,4) x [1,2)
    # A -> C passes 0.05 voxel inside the hot voxel's corner (x + y = 7.05 crosses [4,5)x[3,4) near (4, 3.05))
    C = np.array([7.05 - 0.5, 0.5, 1.5])
    A = np.array([0.5, 7.05 - 0.5, 1.5])
    B = np.array([0.5, 0.5, 1.5])  # around the hot voxel, far from it
    hot_lo = np.array([4.0, 3.0, 1.0])
    assert _box_hits_segment(A, C, hot_lo, hot_lo + 1)
    assert _old_sampled_max(VoxelGrid.interior(field), A, C, np.ones(3), 0.5) == 0.0  # the old reading missed it
    W = np.array([A, B, C])
    assert list(prune_waypoints(world, W, field, tol=0.02)) == [0, 1, 2]
    assert list(prune_waypoints(world, W, None)) == [0, 2]  # collision-free: without the field rule it prunes
