"""The real world beside the prior map: the ``truth:`` world, and what the prior got wrong.

A scenario's ``world:`` is the vehicle's *prior* map, the one every planner plans on; its
optional ``truth:`` (:class:`TruthSpec`) is the real world the sensors see and the flown track
is judged against.  The truth is the same area at the same resolution: :func:`build_truth_world`
builds it on exactly the prior's voxel grid, with no inflation, so its occupancy is the raw
obstacles and seabed and ``world.clearance(points)`` the true distance to the real surfaces.

:func:`map_errors` compares the two obstacle lists (and seabeds): obstacles of the same type and
parameters (within 1e-6) are the same; a remaining truth obstacle paired with a remaining prior
obstacle of the same type whose anchor lies within their size (the larger bounding diameter,
at least :data:`MATCH_MIN_M`) is *shifted* (the chart error, prior minus truth, in metres)
and/or *scaled* (prior size over truth size); an unpaired truth obstacle is *missing* from the
prior, an unpaired prior obstacle a *phantom*.  Pairs are taken nearest first, same-shaped
pairs (a pure shift) before reshaped ones, so the outcome does not depend on list order.

An obstacle's *anchor* is its centre, except a vertical cylinder's, which is the foot of its
axis ``(x, y, z_min)``: a column standing on the seabed scales about its foot.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..formatting import clip_message
from .grid import VoxelGrid
from .scenario import Scenario, TruthSpec, WorldSpec
from .world import World, build_world

__all__ = [
    "MATCH_MIN_M",
    "SAME_TOL",
    "TruthSpec",
    "build_truth_world",
    "map_errors",
    "obstacle_anchor",
    "obstacle_dims",
    "obstacle_extent_m",
    "prior_raw_world",
    "scaled_spec",
    "shifted_spec",
    "truth_as_scenario",
    "truth_spec_as_world",
]

#: parameters equal within this (metres) are the same obstacle
SAME_TOL = 1e-6
#: a chart error up to this far (metres) pairs two obstacles of a type whatever their size
MATCH_MIN_M = 15.0


# ------------------------------------------------------------------ building
def truth_spec_as_world(scenario: Scenario, raw: bool = True) -> WorldSpec:
    """The ``truth:`` section as a :class:`WorldSpec` on the prior's grid.

    The prior's size, origin and resolution (the truth's, when given, equal them), the
    truth's obstacles, the truth's seabed (None: the prior's) with ``min_altitude_m = 0`` (the
    real surface, no planning margin above it) and the prior's voxel map (a voxel map is
    structure both share).  Storage is sparse.

    Parameters
    ----------
    scenario : Scenario
        A scenario with ``truth:``.
    raw : bool
        Seabed with ``min_altitude_m = 0`` (the real surface); False keeps the spec's margin.

    Returns
    -------
    WorldSpec

    Raises
    ------
    InputError
        ``truth``: the scenario has no ``truth:`` section.
    """
    truth = scenario.truth
    if truth is None:
        raise InputError("truth", "the scenario has no 'truth:' section (the prior map is the real world)")
    w = scenario.world
    terrain = truth.terrain if truth.terrain is not None else w.terrain
    if terrain is not None and raw:
        terrain = terrain.model_copy(update={"min_altitude_m": 0.0})
    return WorldSpec(size=w.size, origin=w.origin, resolution=w.resolution, obstacles=list(truth.obstacles),
                     voxel_map=w.voxel_map, terrain=terrain, storage="sparse")


def truth_as_scenario(scenario: Scenario) -> Scenario:
    """The scenario as if the truth were the map: ``world:`` = the truth, its currents, no ``truth:``.

    For oracles and feasibility checks (can the real world be crossed at all?); the
    vehicle, planner, endpoints and source path are the scenario's.
    """
    truth = scenario.truth
    if truth is None:
        return scenario
    currents = truth.currents if truth.currents is not None else scenario.currents
    world = truth_spec_as_world(scenario, raw=False)
    return scenario.model_copy(update={"world": world, "currents": currents, "truth": None})


def _base_dir(scenario: Scenario, base_dir: str | None) -> str | None:
    if base_dir is not None:
        return base_dir
    return str(Path(scenario.source_path).parent) if scenario.source_path else None


def _prior_grid(scenario: Scenario, base_dir: str | None) -> VoxelGrid:
    w = scenario.world
    if w.voxel_map is None and w.terrain is None:
        assert w.size is not None  # WorldSpec requires a size, a voxel map or a terrain
        return VoxelGrid.from_size(w.size, w.resolution_xyz, w.origin, field="world.size", with_field=False)
    if w.voxel_map is None:  # the seabed sets the prior's extent (no occupancy needed)
        from .terrain import terrain_grid

        return terrain_grid(w, base_dir, with_field=False, dense=False)[1]
    # a voxel map sets the prior's extent: build it (raw, no inflation) for its grid
    return build_world(w, 0.0, 0.0, False, base_dir=base_dir, with_field=False, storage="sparse").grid


def _grid_text(g: VoxelGrid) -> str:
    o = ", ".join(f"{float(v):g}" for v in g.origin)
    r = ", ".join(f"{float(v):g}" for v in g.resolution)
    return f"origin ({o}) m, resolution ({r}) m, {g.shape[0]}x{g.shape[1]}x{g.shape[2]} voxels"


def _same_grid(a: VoxelGrid, b: VoxelGrid, axes: int = 3) -> bool:
    return (tuple(a.shape[:axes]) == tuple(b.shape[:axes])
            and bool(np.allclose(a.origin[:axes], b.origin[:axes], rtol=0, atol=1e-9))
            and bool(np.allclose(a.resolution, b.resolution, rtol=1e-12, atol=0)))


def _terrain_world_on(spec: WorldSpec, grid: VoxelGrid, base_dir: str | None) -> World:
    """The truth's seabed world on the prior's grid (a seabed deeper or shallower than the prior's
    gives another vertical extent; the truth keeps the prior's)."""
    from .obstacles import obstacle_from_spec
    from .store import build_block_occupancy
    from .terrain import terrain_grid

    terrain, own = terrain_grid(spec, base_dir, with_field=False, dense=False)
    if not _same_grid(own, grid, axes=2):
        raise InputError("truth.terrain", clip_message(
            f"must cover the prior's area ({_grid_text(grid)}; the truth is the same area at the same "
            f"resolution); the truth's seabed gives {_grid_text(own)}"))
    terrain.grid = grid
    obstacles = [obstacle_from_spec(o) for o in spec.obstacles]
    occ = build_block_occupancy(grid, obstacles, 0.0, terrain, 0.0)
    return World(grid, obstacles, occ, 0.0, None, terrain, {}, storage="sparse", terrain_clearance_m=0.0)


def prior_raw_world(scenario: Scenario, base_dir: str | None = None) -> World:
    """The prior map (``world:``) built raw: no vehicle radius, margin or growth, sparse.

    What the prior says is solid: the sensed voxels it holds already need no new obstacle, and
    without a ``truth:`` it is the truth (the prior is right).
    """
    return build_world(scenario.world, 0.0, 0.0, False, base_dir=_base_dir(scenario, base_dir), with_field=False,
                       storage="sparse", scenario=scenario)


def build_truth_world(scenario: Scenario, base_dir: str | None = None,
                      prior_grid: VoxelGrid | None = None) -> World | None:
    """The real world of a scenario as a :class:`World` on exactly the prior's voxel grid.

    Built with no vehicle radius, no safety margin and no conservative growth, sparse:
    its occupancy is the raw obstacles (and seabed), what the sensors ray-cast through, and
    ``clearance(points)`` is the true distance (metres) to the real surfaces.

    Parameters
    ----------
    scenario : Scenario
        The scenario (``world:`` the prior, ``truth:`` the real world).
    base_dir : str, optional
        Directory relative data paths are resolved against (default: the scenario file's).
    prior_grid : VoxelGrid, optional
        The prior world's grid when it is already built (saves building it again for a
        seabed or voxel-map prior).

    Returns
    -------
    World or None
        None when the scenario has no ``truth:``.

    Raises
    ------
    InputError
        ``truth.terrain``: the truth's seabed covers another area or resolution than the prior's
        (a different depth range is fine: the truth is built on the prior's vertical extent).
    """
    if scenario.truth is None:
        return None
    bd = _base_dir(scenario, base_dir)
    spec = truth_spec_as_world(scenario)
    if scenario.truth.terrain is not None and spec.voxel_map is None:
        want = prior_grid if prior_grid is not None else _prior_grid(scenario, bd)
        return _terrain_world_on(spec, want, bd)
    world = build_world(spec, 0.0, 0.0, False, base_dir=bd, with_field=False, storage="sparse")
    if spec.voxel_map is not None or prior_grid is not None:
        want = prior_grid if prior_grid is not None else _prior_grid(scenario, bd)
        if not _same_grid(world.grid, want):
            raise InputError("truth.terrain" if scenario.truth.terrain is not None else "truth",
                             clip_message(f"must give the prior's grid ({_grid_text(want)}; the truth is the same area "
                                          f"at the same resolution); the truth's seabed gives {_grid_text(world.grid)}"))
    return world


# ------------------------------------------------------------------ obstacle geometry (spec dicts)
def _spec_dict(spec: Any) -> dict:
    return spec.model_dump(mode="json") if hasattr(spec, "model_dump") else dict(spec)


def obstacle_anchor(spec: Any) -> np.ndarray:
    """The point (metres) an obstacle is charted by: its centre; a cylinder's axis foot ``(x, y, z_min)``."""
    d = _spec_dict(spec)
    t = d["type"]
    if t == "box":
        return 0.5 * (np.asarray(d["min"], float) + np.asarray(d["max"], float))
    if t == "cylinder":
        return np.array([d["center"][0], d["center"][1], d["z_min"]], dtype=float)
    return np.asarray(d["center"], dtype=float)


def obstacle_centre(spec: Any) -> np.ndarray:
    """The geometric centre (metres) of an obstacle (a cylinder's mid-height on its axis)."""
    d = _spec_dict(spec)
    if d["type"] == "cylinder":
        return np.array([d["center"][0], d["center"][1], 0.5 * (d["z_min"] + d["z_max"])], dtype=float)
    return obstacle_anchor(d)


def obstacle_dims(spec: Any) -> np.ndarray:
    """The shape parameters (metres): sphere ``[r]``, box edge lengths, cylinder ``[r, height]``, ellipsoid radii."""
    d = _spec_dict(spec)
    t = d["type"]
    if t == "sphere":
        return np.array([d["radius"]], dtype=float)
    if t == "box":
        return np.asarray(d["max"], float) - np.asarray(d["min"], float)
    if t == "cylinder":
        return np.array([d["radius"], d["z_max"] - d["z_min"]], dtype=float)
    return np.asarray(d["radii"], dtype=float)


def obstacle_extent_m(spec: Any) -> float:
    """The radius (metres) of the obstacle's bounding sphere about its centre."""
    d = _spec_dict(spec)
    dims = obstacle_dims(d)
    t = d["type"]
    if t == "sphere":
        return float(dims[0])
    if t == "box":
        return 0.5 * float(np.linalg.norm(dims))
    if t == "cylinder":
        return float(math.hypot(dims[0], 0.5 * dims[1]))
    return float(np.max(dims))


def shifted_spec(spec: Any, shift_m) -> dict:
    """The obstacle moved by ``shift_m`` (3 floats, metres), as a spec dict."""
    d = _spec_dict(spec)
    v = [float(x) for x in np.asarray(shift_m, float).reshape(3)]
    t = d["type"]
    if t == "box":
        return {"type": t, "min": [a + b for a, b in zip(d["min"], v)], "max": [a + b for a, b in zip(d["max"], v)]}
    if t == "cylinder":
        return {"type": t, "center": [d["center"][0] + v[0], d["center"][1] + v[1]], "radius": d["radius"],
                "z_min": d["z_min"] + v[2], "z_max": d["z_max"] + v[2]}
    out = dict(d)
    out["center"] = [a + b for a, b in zip(d["center"], v)]
    return out


def scaled_spec(spec: Any, factor: float) -> dict:
    """The obstacle scaled by ``factor`` (> 0) about its anchor (:func:`obstacle_anchor`), as a spec dict."""
    d = _spec_dict(spec)
    s = float(factor)
    t = d["type"]
    if t == "sphere":
        return {"type": t, "center": list(d["center"]), "radius": d["radius"] * s}
    if t == "ellipsoid":
        return {"type": t, "center": list(d["center"]), "radii": [r * s for r in d["radii"]]}
    if t == "box":
        c = obstacle_anchor(d)
        h = 0.5 * s * obstacle_dims(d)
        return {"type": t, "min": [float(x) for x in c - h], "max": [float(x) for x in c + h]}
    return {"type": t, "center": list(d["center"]), "radius": d["radius"] * s, "z_min": d["z_min"],
            "z_max": d["z_min"] + (d["z_max"] - d["z_min"]) * s}


# ------------------------------------------------------------------ what the prior got wrong
def _r6(v) -> Any:
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_r6(x) for x in np.asarray(v, dtype=float).reshape(-1)]
    x = round(float(v), 6)
    return 0.0 if x == 0 else x


def _entry(spec: dict, index: int) -> dict:
    return {"index": index, "type": spec["type"], "centre": _r6(obstacle_centre(spec)),
            "size_m": _r6(obstacle_extent_m(spec))}


def _same_params(a: dict, b: dict) -> bool:
    if a["type"] != b["type"]:
        return False
    return (bool(np.all(np.abs(obstacle_anchor(a) - obstacle_anchor(b)) <= SAME_TOL))
            and bool(np.all(np.abs(obstacle_dims(a) - obstacle_dims(b)) <= SAME_TOL)))


def match_obstacles(truth: list, prior: list, match_min_m: float = MATCH_MIN_M) -> dict:
    """Pair truth and prior obstacles (see the module docs): exact pairs, near pairs, the rest.

    Parameters
    ----------
    truth, prior : list of obstacle specs (pydantic or dicts)
    match_min_m : float
        The smallest pairing distance (metres) whatever the obstacles' size.

    Returns
    -------
    dict
        ``same`` and ``near``: lists of (truth index, prior index); ``missing``: truth indices;
        ``phantom``: prior indices.
    """
    from scipy.spatial import cKDTree

    T = [_spec_dict(s) for s in truth]
    P = [_spec_dict(s) for s in prior]
    free_t = set(range(len(T)))
    free_p = set(range(len(P)))
    same: list[tuple[int, int]] = []
    near: list[tuple[int, int]] = []
    if not T or not P:
        return {"same": same, "near": near, "missing": sorted(free_t), "phantom": sorted(free_p)}
    anchors_p = np.array([obstacle_anchor(o) for o in P])
    extent_p = np.array([obstacle_extent_m(o) for o in P])
    tree = cKDTree(anchors_p)  # candidates by anchor distance: no all-pairs loop over big lists
    for i in range(len(T)):
        for j in sorted(tree.query_ball_point(obstacle_anchor(T[i]), 2.0 * SAME_TOL)):
            if j in free_p and _same_params(T[i], P[j]):
                same.append((i, j))
                free_t.discard(i)
                free_p.discard(j)
                break
    cands: list[tuple[int, float, int, int]] = []
    far = 2.0 * float(extent_p.max())
    for i in sorted(free_t):
        ai, di, ri = obstacle_anchor(T[i]), obstacle_dims(T[i]), obstacle_extent_m(T[i])
        for j in sorted(tree.query_ball_point(ai, max(2.0 * ri, far, float(match_min_m)))):
            if j not in free_p or P[j]["type"] != T[i]["type"]:
                continue
            dist = float(np.linalg.norm(anchors_p[j] - ai))
            gate = max(2.0 * ri, 2.0 * float(extent_p[j]), float(match_min_m))
            if dist <= gate:
                reshaped = int(not bool(np.all(np.abs(obstacle_dims(P[j]) - di) <= SAME_TOL)))
                cands.append((reshaped, dist, i, j))
    for _reshaped, _dist, i, j in sorted(cands):
        if i in free_t and j in free_p:
            near.append((i, j))
            free_t.discard(i)
            free_p.discard(j)
    return {"same": same, "near": sorted(near), "missing": sorted(free_t), "phantom": sorted(free_p)}


def _seabed_error(scenario: Scenario, base_dir: str | None) -> dict | None:
    truth = scenario.truth
    if truth is None or truth.terrain is None or scenario.world.terrain is None:
        return None
    from .terrain import terrain_grid

    bd = _base_dir(scenario, base_dir)
    prior_t, grid = terrain_grid(scenario.world, bd, with_field=False, dense=False)
    truth_t, _ = terrain_grid(truth_spec_as_world(scenario), bd, with_field=False, dense=False)
    ix, iy = np.meshgrid(np.arange(grid.shape[0]), np.arange(grid.shape[1]), indexing="ij")
    x = grid.origin[0] + (ix.ravel() + 0.5) * grid.resolution[0]
    y = grid.origin[1] + (iy.ravel() + 0.5) * grid.resolution[1]
    diff = np.asarray(truth_t.seabed(x, y), dtype=float) - np.asarray(prior_t.seabed(x, y), dtype=float)
    diff = diff[np.isfinite(diff)]
    if diff.size == 0:
        return None
    return {"bias_mean_m": _r6(float(np.mean(diff))), "rms_m": _r6(float(np.sqrt(np.mean(diff ** 2)))),
            "max_abs_m": _r6(float(np.max(np.abs(diff)))), "n_columns": int(diff.size),
            "convention": "true seabed elevation minus the prior's"}


def map_errors(scenario: Scenario, base_dir: str | None = None, match_min_m: float = MATCH_MIN_M) -> dict:
    """What the prior map (``world:``) got wrong about the real world (``truth:``), JSON-able.

    Parameters
    ----------
    scenario : Scenario
        The scenario; without ``truth:`` the prior is right (every count 0).
    base_dir : str, optional
        Directory relative terrain paths are resolved against (default: the scenario file's).
    match_min_m : float
        The smallest distance (metres) at which two obstacles of a type are paired.

    Returns
    -------
    dict
        ``missing`` (truth obstacles the prior lacks: ``index`` in ``truth.obstacles``, ``type``,
        ``centre``, ``size_m`` the bounding radius), ``shifted`` (also ``prior_index``, ``shift_m``
        = prior anchor minus true anchor, ``distance_m``), ``scaled`` (also ``prior_index``,
        ``scale`` = prior size / true size, ``scale_axes`` per shape parameter), ``phantom``
        (prior obstacles not in the truth; ``index`` in ``world.obstacles``), ``n_missing``,
        ``n_shifted``, ``n_scaled``, ``n_phantom``, and ``seabed``: ``bias_mean_m`` (true minus
        prior seabed elevation, mean over the grid's columns), ``rms_m``, ``max_abs_m``, or None
        when the truth gives no seabed of its own.  Each sign is the one its generator
        parameter has (:class:`~ftastar.experiments.map_error.MapErrorSpec`).
    """
    out: dict[str, Any] = {"missing": [], "shifted": [], "scaled": [], "phantom": []}
    if scenario.truth is None:
        out.update(n_missing=0, n_shifted=0, n_scaled=0, n_phantom=0, seabed=None)
        return out
    T = [_spec_dict(s) for s in scenario.truth.obstacles]
    P = [_spec_dict(s) for s in scenario.world.obstacles]
    m = match_obstacles(T, P, match_min_m)
    for i, j in m["near"]:
        shift = obstacle_anchor(P[j]) - obstacle_anchor(T[i])
        if float(np.max(np.abs(shift))) > SAME_TOL:
            out["shifted"].append({**_entry(T[i], i), "prior_index": j, "shift_m": _r6(shift),
                                   "distance_m": _r6(float(np.linalg.norm(shift)))})
        dt, dp = obstacle_dims(T[i]), obstacle_dims(P[j])
        if float(np.max(np.abs(dp - dt))) > SAME_TOL:
            axes = dp / dt
            out["scaled"].append({**_entry(T[i], i), "prior_index": j,
                                  "scale": _r6(float(np.exp(np.mean(np.log(axes))))), "scale_axes": _r6(axes)})
    out["missing"] = [_entry(T[i], i) for i in m["missing"]]
    out["phantom"] = [_entry(P[j], j) for j in m["phantom"]]
    for k in ("missing", "shifted", "scaled", "phantom"):
        out[f"n_{k}"] = len(out[k])
    out["seabed"] = _seabed_error(scenario, base_dir)
    return out
