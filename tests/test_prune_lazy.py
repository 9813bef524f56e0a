"""Eq. 27 pruning on a lazily filled field: the bounded walk decides as the two full walks, filling less.

:func:`ftastar.world.validity.segment_within` must give the decision of
``segment_free and segment_max <= thr``; :func:`ftastar.path.prune.prune_waypoints` on a
block field filled on demand must keep exactly the waypoints of a plain reference over the
completely filled field, and fill no more blocks than the eager pruning (both walks over every
free shortcut) did.  The safety field's culled evaluation must equal a direct evaluation.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftastar.experiments.generator import generate
from ftastar.fields import SafetyFieldParams, safety_field
from ftastar.fields.safety import Motion, SafetyField, build_safety_field, gaussian, with_field_blocks
from ftastar.path.prune import prune_indices, prune_waypoints
from ftastar.pipeline import prepare, run
from ftastar.world.obstacles import Box, Cylinder, Ellipsoid, Sphere
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.store import dense_field_from_blocks
from ftastar.world.validity import NOT_WITHIN, WITHIN, WITHIN_UNKNOWN, dense_field_view, segment_free, segment_max, segment_within

PARAMS = SafetyFieldParams(sigma_m=3.0)
MOTION = Motion(1.5, 0.2, (20.0, 0.0, 0.0))


def _with_storage(sc, storage: str):
    d = sc.model_dump(mode="python", exclude_none=True)
    d["world"]["storage"] = storage
    d.pop("source_path", None)
    return scenario_from_dict(d)


@pytest.fixture(scope="module")
def setups():
    sc = generate({"obstacles": 40, "size": [320.0, 64.0, 32.0], "size_range": [4.0, 14.0]}, 5).scenario
    return {storage: prepare(_with_storage(sc, storage)) for storage in ("dense", "sparse")}


@pytest.fixture(scope="module")
def worlds(setups):
    return {k: s.world for k, s in setups.items()}


@pytest.fixture(scope="module")
def grid_path(setups):
    """The FT-A* grid path (every node) of the generated problem: the input pruning gets."""
    res, _ = run(setups["sparse"], "ft-astar")
    assert res.found
    return np.ascontiguousarray(res.waypoints, dtype=np.float64)


@pytest.fixture(scope="module")
def dense_field(worlds):
    return build_safety_field(worlds["dense"], PARAMS, MOTION)[0]


def _free_points(world, rng, n):
    pts = []
    lo = world.grid.origin + 1.0
    hi = world.grid.origin + world.grid.shape * world.grid.resolution - 1.0
    while len(pts) < n:
        p = rng.uniform(lo, hi)
        if segment_free(world.occupancy, p, p):
            pts.append(p)
    return np.array(pts)


def _reference_prune(world, P, field_view, tol):
    """Farthest-first eq. 27 with the two full walks, in plain Python (the rule as documented)."""
    occ = world.occupancy
    prof = [max(0.0, segment_max(field_view, occ, P[i], P[i + 1])) for i in range(len(P) - 1)]
    keep, a = [0], 0
    while a < len(P) - 1:
        nxt = a + 1
        for j in range(len(P) - 1, a + 1, -1):
            if segment_free(occ, P[a], P[j]) and segment_max(field_view, occ, P[a], P[j]) <= max(prof[a:j]) + tol:
                nxt = j
                break
        keep.append(nxt)
        a = nxt
    return keep


def test_segment_within_is_free_and_max_below_the_bound(worlds, dense_field):
    w = worlds["dense"]
    view = dense_field_view(dense_field)
    rng = np.random.default_rng(0)
    P, Q = _free_points(w, rng, 150), _free_points(w, rng, 150)
    seen = set()
    for p, q, thr in zip(P, Q, rng.uniform(0.0, 1.2, len(P))):
        want = segment_free(w.occupancy, p, q) and segment_max(view, w.occupancy, p, q) <= thr
        got = segment_within(view, w.occupancy, p, q, thr)
        assert got == (WITHIN if want else NOT_WITHIN)
        seen.add((bool(segment_free(w.occupancy, p, q)), got))
    assert {(True, WITHIN), (True, NOT_WITHIN), (False, NOT_WITHIN)} <= seen  # every case was exercised


def test_segment_within_asks_for_a_block_only_when_the_segment_is_free(worlds):
    w = worlds["sparse"]
    rng = np.random.default_rng(1)
    P, Q = _free_points(w, rng, 60), _free_points(w, rng, 60)
    for p, q in zip(P, Q):
        f = SafetyField(w, PARAMS, MOTION)  # nothing filled yet
        view = f.view()
        got = segment_within(view, w.occupancy, p, q, 0.5)
        if not segment_free(w.occupancy, p, q):
            assert got == NOT_WITHIN and view.need[0] == 0  # blocked: no field block is needed
        else:
            # free: the walk reads the field up to the first unfilled block (or none if all are zero)
            assert got in (WITHIN, WITHIN_UNKNOWN)
            assert (view.need[0] == 1) == (got == WITHIN_UNKNOWN)
            if got == WITHIN_UNKNOWN:
                f.fill_blocks(view.need[1:2])
                view = f.view()
                view.need[0] = 0
                full = with_field_blocks(SafetyField(w, PARAMS, MOTION),
                                         lambda v, p=p, q=q: segment_max(v, w.occupancy, p, q))
                # one block further on: settled if the field exceeds the bound there, otherwise it asks on
                r = segment_within(view, w.occupancy, p, q, 0.5)
                assert r != WITHIN or full <= 0.5


@pytest.mark.parametrize("tol", [-0.01, 0.0, 0.02])
def test_lazy_pruning_keeps_the_reference_waypoints_and_fills_less(worlds, dense_field, grid_path, tol):
    w = worlds["sparse"]
    P = grid_path
    ref = _reference_prune(worlds["dense"], P, dense_field_view(dense_field), tol)
    assert len(ref) < len(P) and ref != list(prune_waypoints(w, P, None))  # the field rule matters here
    lazy = SafetyField(w, PARAMS, MOTION)
    got = prune_waypoints(w, P, lazy, tol=tol)
    assert list(got) == ref
    assert list(prune_waypoints(worlds["dense"], P, dense_field, tol=tol)) == ref  # the dense field too
    eager = SafetyField(w, PARAMS, MOTION)
    old = with_field_blocks(eager, lambda v: prune_indices(w.occupancy, v, True, P, tol))
    assert list(old) == ref
    assert lazy.stats["filled_blocks"] < eager.stats["filled_blocks"]  # blocks past a refusal are not computed


def test_field_of_every_primitive_equals_a_direct_evaluation():
    """The field (ellipsoid distances bounded, Gaussians in place) equals the Gaussian of every exact distance."""
    from types import SimpleNamespace

    from ftastar.world.grid import VoxelGrid

    g = VoxelGrid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (44, 40, 36))
    obs = [Sphere((10.0, 12.0, 9.0), 4.0), Box((25.0, 5.0, 20.0), (31.0, 15.0, 24.5)),
           Cylinder((30.0, 30.0), 3.5, 4.0, 20.0), Ellipsoid((14.0, 28.0, 22.0), (6.0, 2.5, 4.0))]
    world = SimpleNamespace(grid=g, obstacles=obs, terrain=None, voxel_map=None)
    X, Y, Z = np.meshgrid(*(g.axis_centres(a) for a in range(3)), indexing="ij")
    for params in (SafetyFieldParams(sigma_m=2.0), SafetyFieldParams(sigma_m=1.5, combine="max", cutoff=0.2)):
        motion = Motion(1.0)
        got = VoxelGrid.interior(build_safety_field(world, params, motion)[0])
        sigma = params.sigma_m * (1.0 + params.k_v * 1.0)
        want = np.zeros(g.shape, dtype=np.float32)
        for ob in obs:
            e = gaussian(ob.signed_distance(X, Y, Z), sigma, 1.0).astype(np.float32)
            e[e < np.float32(params.cutoff)] = 0.0
            want = want + e if params.combine == "sum" else np.maximum(want, e)
        assert np.count_nonzero(want) > 1000
        assert np.array_equal(got, want)


def test_box_distance_at_points_equals_the_broadcast_form():
    rng = np.random.default_rng(3)
    b = Box((1.0, -2.0, 3.0), (4.5, 6.0, 3.5))
    P = np.vstack([rng.uniform(-10.0, 10.0, (2000, 3)), np.round(rng.uniform(-5.0, 7.0, (500, 3)) * 2) / 2])
    x, y, z = (np.ascontiguousarray(P[:, i]) for i in range(3))
    assert np.array_equal(b.signed_distance(x, y, z), b.signed_distance(x[:, None], y[:, None], z[:, None])[:, 0])
    # a block of voxel centres (the field's slabs): the same values as the numpy form on the full grid
    xs, ys, zs = np.arange(-3.5, 9.0), np.linspace(-6.0, 8.0, 15), np.arange(0.5, 7.0, 0.5)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    got = b.signed_distance(xs[:, None, None], ys[None, :, None], zs[None, None, :])
    assert np.array_equal(got, b.signed_distance(X.ravel(), Y.ravel(), Z.ravel()).reshape(X.shape))
    assert np.array_equal(got, b.signed_distance(X[..., None], Y[..., None], Z[..., None])[..., 0])


def test_block_field_filled_by_pruning_equals_the_dense_field(worlds, dense_field, grid_path):
    w = worlds["sparse"]
    f = safety_field(w, PARAMS, MOTION)
    prune_waypoints(w, grid_path, f, tol=0.02)
    got = dense_field_from_blocks(w.occupancy, w.grid, f.view())
    filled = np.zeros(int(np.prod(w.occupancy.nblocks)), dtype=bool)
    filled[f.view().slot >= 0] = True
    assert filled.any()
    assert np.array_equal(got[got != 0], dense_field[got != 0])


def test_ellipsoid_distance_within_is_the_distance_up_to_the_bound():
    rng = np.random.default_rng(4)
    ob = Ellipsoid((1.0, 2.0, -1.0), (7.0, 2.0, 3.5))
    P = rng.uniform(-30.0, 30.0, (20000, 3))
    d = ob.signed_distance(P[:, 0], P[:, 1], P[:, 2])
    for beyond in (4.0, 10.0, 25.0):
        got = ob.distance_within(P[:, 0], P[:, 1], P[:, 2], beyond)
        near = d <= beyond
        assert near.sum() > 50 and (~near).sum() > 50
        assert np.array_equal(got[near], d[near])  # exact wherever it is at most the bound
        assert np.all((got[~near] == d[~near]) | (got[~near] == np.inf))  # elsewhere: the distance or inf
        assert np.any(np.isinf(got[~near]))
