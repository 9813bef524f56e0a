"""D* Lite: after random obstacle insertions/removals and start moves its cost equals Dijkstra's and A*'s."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ftastar.fields import Motion, SafetyFieldParams, safety_field
from ftastar.search import COST_DISTANCE, COST_PAPER, COST_RISK, CostModel, space_for
from ftastar.search.dstar import DStarLite
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.scenario import WorldSpec
from ftastar.world.update import apply_map_change, change_box_of
from ftastar.world.world import build_world

BASE = [{"type": "sphere", "center": [12, 13, 11], "radius": 4},
        {"type": "box", "min": [17, 10, 12], "max": [22, 26, 24]}]
SIZE = (30, 28, 26)
GOAL = np.array([27, 25, 23])
MOTION = Motion(1.0, 0.5, (10.0, 0.0, 0.0))
PARAMS = {COST_DISTANCE: np.zeros(1), COST_RISK: np.array([4.0]), COST_PAPER: np.array([3.0, 1.0] + [0.0] * 10)}


def _edge_cost(mode, length, eu, ev):
    if mode == COST_DISTANCE:
        return length
    if mode == COST_RISK:
        return length * (1 + 4.0 * 0.5 * (eu + ev))
    return 3.0 * ev + 1.0 * length


def dijkstra_cost(world, field, mode, start, goal):
    """Cost of the shortest path on the explicit 26-connected graph (no corner cutting), scipy's Dijkstra."""
    dist, shape = dijkstra_from(world, field, mode, start)
    return float(dist[int(np.ravel_multi_index(tuple(np.asarray(goal) + 1), shape))])


def dijkstra_from(world, field, mode, start):
    """scipy's Dijkstra distances from ``start`` over the padded grid's flat indices, and the padded shape."""
    blocked = world.blocked.astype(bool)  # padded
    E = field.values if field is not None else np.zeros(blocked.shape, np.float32)
    shape = blocked.shape
    idx = np.arange(blocked.size).reshape(shape)
    rows, cols, w = [], [], []
    inner = (slice(1, -1),) * 3
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for dk in (-1, 0, 1):
                if not (di or dj or dk):
                    continue
                ok = ~blocked[inner]
                # the bounding box of the move must be free
                for a in range(min(0, di), max(0, di) + 1):
                    for b in range(min(0, dj), max(0, dj) + 1):
                        for c in range(min(0, dk), max(0, dk) + 1):
                            nx, ny, nz = shape
                            ok &= ~blocked[1 + a:nx - 1 + a, 1 + b:ny - 1 + b, 1 + c:nz - 1 + c]
                u = idx[inner][ok]
                v = idx[1 + di:shape[0] - 1 + di, 1 + dj:shape[1] - 1 + dj, 1 + dk:shape[2] - 1 + dk][ok]
                length = float(np.sqrt(di * di + dj * dj + dk * dk))
                eu = E.reshape(-1)[u].astype(np.float64)
                ev = E.reshape(-1)[v].astype(np.float64)
                rows.append(u)
                cols.append(v)
                # + 1e-300: an explicit zero weight would vanish from the sparse matrix
                w.append(np.broadcast_to(_edge_cost(mode, length, eu, ev), u.shape) + 1e-300)
    g = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(blocked.size,) * 2).tocsr()
    s = int(np.ravel_multi_index(tuple(np.asarray(start) + 1), shape))
    return dijkstra(g, indices=s), shape


def _astar_cost_model(mode, field):
    if mode != COST_PAPER:
        return CostModel(mode=mode, node_cost=field, params=PARAMS[mode])
    # eq. 20's edge with alpha = 0 and beta = w_dist: a consistent heuristic, so A* is optimal for it
    p = np.array([3.0, 1.0, 0.0, 0.0, 0.2, 0.6, 1.0, 1.0, 0.2, 0.6, 1.0, 0.0])
    return CostModel(mode=mode, node_cost=field, params=p)


@pytest.mark.slow
@pytest.mark.parametrize("storage", ["sparse", "dense"])
@pytest.mark.parametrize("mode", [COST_DISTANCE, COST_RISK, COST_PAPER], ids=["distance", "risk", "paper"])
def test_dstar_lite_equals_dijkstra_and_astar_after_changes(storage, mode):
    rng = np.random.default_rng(7 + mode)
    world = build_world(WorldSpec(size=SIZE, resolution=1.0, obstacles=BASE, storage=storage), 0.5, 0.5, True,
                        storage=storage)
    field = safety_field(world, SafetyFieldParams(sigma_m=1.5), MOTION) if mode != COST_DISTANCE else None
    ds = DStarLite(world, CostModel(mode=mode, node_cost=field, params=PARAMS[mode]), GOAL)
    start = np.array([2, 2, 2])
    for step in range(5):
        r = ds.compute(start)
        ref = dijkstra_cost(world, field, mode, start, GOAL)
        a = space_for(world).search(start, GOAL, _astar_cost_model(mode, field))
        assert r.cost == pytest.approx(ref, abs=1e-9) and r.cost == pytest.approx(a.cost, abs=1e-9)
        assert r.status == "found" and tuple(r.path_vox[0]) == tuple(start) and tuple(r.path_vox[-1]) == tuple(GOAL)
        assert world.polyline_free(world.grid.voxel_to_world(r.path_vox))
        # the vehicle moves along the path; a sensed obstacle appears ahead, sometimes one of the map's goes away
        start = r.path_vox[min(3, len(r.path_vox) - 2)]
        ahead = world.grid.voxel_to_world(r.path_vox[min(9, len(r.path_vox) - 1)][None])[0]
        ob = obstacle_from_spec({"type": "sphere", "center": (ahead + rng.normal(0, 1.5, 3)).tolist(),
                                 "radius": float(rng.uniform(1.5, 3.0))})
        changed = [ob]
        world.obstacles.append(ob)
        if step == 2:
            changed.append(world.obstacles.pop(0))
        change = apply_map_change(world, *change_box_of(changed))
        if not world.is_free(world.grid.voxel_to_world(start[None]))[0] or \
                not world.is_free(world.grid.voxel_to_world(GOAL[None]))[0]:
            break
        ds.update(change, start)


def test_no_path_is_a_normal_result():
    world = build_world(WorldSpec(size=SIZE, resolution=1.0, obstacles=[]), 0.5, 0.5, True)
    ds = DStarLite(world, CostModel(), GOAL)
    assert ds.compute([2, 2, 2]).status == "found"
    wall = obstacle_from_spec({"type": "box", "min": [14, -1, -1], "max": [16, 30, 30]})
    world.obstacles.append(wall)
    ds.update(apply_map_change(world, *change_box_of([wall])), [2, 2, 2])
    r = ds.compute([2, 2, 2])
    assert r.status == "no_path" and r.cost == float("inf") and len(r.path_vox) == 0


def test_unsupported_cost_is_refused():
    from ftastar.search import COST_TRAVEL

    world = build_world(WorldSpec(size=SIZE, resolution=1.0, obstacles=[]), 0.5, 0.5, True)
    with pytest.raises(ValueError, match="COST_DISTANCE"):
        DStarLite(world, CostModel(mode=COST_TRAVEL), GOAL)


def _dijkstra_to_set(world, field, mode, start, goal_vox):
    """min over the goal voxels of scipy's Dijkstra distance from the start (the explicit graph above)."""
    dist, shape = dijkstra_from(world, field, mode, start)
    return float(dist[np.ravel_multi_index(tuple((np.asarray(goal_vox) + 1).T), shape)].min())


@pytest.mark.parametrize("mode", [COST_DISTANCE, COST_RISK], ids=["distance", "risk"])
def test_dstar_lite_to_a_goal_region_equals_dijkstra_to_the_set_after_changes(mode):
    """A goal region: every goal voxel is a source of the backward search; the cost is the cheapest
    goal voxel's, before and after map updates (oracle: Dijkstra to each goal voxel, and the A*
    kernel's goal-set search)."""
    from ftastar.world.goal_region import GoalVoxels

    rng = np.random.default_rng(11 + mode)
    world = build_world(WorldSpec(size=SIZE, resolution=1.0, obstacles=BASE), 0.5, 0.5, True)
    field = safety_field(world, SafetyFieldParams(sigma_m=1.5), MOTION) if mode != COST_DISTANCE else None
    lo = np.array([22, 18, 14])
    box = np.ones((5, 7, 4), dtype=bool)
    centres = world.grid.voxel_to_world(np.argwhere(box) + lo)
    box.reshape(-1)[:] &= world.is_free(centres)
    goal_set = GoalVoxels(lo=lo, mask=box)
    goal_vox = goal_set.voxels()
    ds = DStarLite(world, CostModel(mode=mode, node_cost=field, params=PARAMS[mode]), GOAL, goal_set=goal_set)
    start = np.array([2, 2, 2])
    for step in range(3):
        r = ds.compute(start)
        free_goals = goal_vox[world.is_free(world.grid.voxel_to_world(goal_vox))]
        ref = _dijkstra_to_set(world, field, mode, start, free_goals)
        a = space_for(world).search(start, GOAL, _astar_cost_model(mode, field), goal_set=goal_set)
        assert r.status == "found" and r.cost == pytest.approx(ref, abs=1e-9) and r.cost == pytest.approx(a.cost, abs=1e-9)
        end = r.path_vox[-1]
        assert any((end == gv).all() for gv in free_goals) and tuple(r.path_vox[0]) == tuple(start)
        # a sensed obstacle appears on the way to the region (and over part of it once)
        start = r.path_vox[min(3, len(r.path_vox) - 2)]
        ahead = world.grid.voxel_to_world(r.path_vox[min(9 if step != 1 else len(r.path_vox) - 1,
                                                         len(r.path_vox) - 1)][None])[0]
        ob = obstacle_from_spec({"type": "sphere", "center": (ahead + rng.normal(0, 1.0, 3)).tolist(),
                                 "radius": float(rng.uniform(1.5, 2.5))})
        world.obstacles.append(ob)
        ds.update(apply_map_change(world, *change_box_of([ob])), start)
        if not world.is_free(world.grid.voxel_to_world(start[None]))[0]:
            break
