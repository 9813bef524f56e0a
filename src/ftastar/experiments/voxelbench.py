"""Run our A* on MovingAI voxel benchmark scenarios and compare with the published optima."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InputError
from ..search import GridSearchSpace
from ..world.grid import VoxelGrid
from ..world.movingai import VoxelMap, VoxelScenario, read_3dmap, read_3dscen

MATCH_RTOL = 1e-3


def warm_up() -> float:
    """Load (or compile) the search kernel on a tiny grid; returns seconds taken."""
    t0 = time.perf_counter()
    g = VoxelGrid(np.zeros(3), np.ones(3), (3, 3, 3))
    b = g.new_padded(np.uint8, 0, border=1)
    GridSearchSpace(g, b).search((0, 0, 0), (2, 2, 2))
    return time.perf_counter() - t0


def check_scenarios(vmap: VoxelMap, scens: list[VoxelScenario], scen_path: str) -> None:
    """Raise InputError (``file:line``) unless every scenario fits the map.

    Start and goal must be voxels inside the map and free; the listed optimum
    must be a finite number >= 0 (``inf``/``nan`` are not optima).
    """
    shape = np.asarray(vmap.blocked.shape, dtype=np.int64)
    for sc in scens:
        where = f"{scen_path}:{sc.line}"
        for which, v in (("start", sc.start), ("goal", sc.goal)):
            ijk = np.asarray(v, dtype=np.int64)
            if bool(np.any(ijk < 0)) or bool(np.any(ijk >= shape)):
                raise InputError(where, f"{which} voxel {tuple(v)} lies outside the map "
                                        f"(0..{shape[0] - 1}, 0..{shape[1] - 1}, 0..{shape[2] - 1})")
            if vmap.blocked[v[0], v[1], v[2]]:
                raise InputError(where, f"{which} voxel {tuple(v)} is blocked in the map")
        if not np.isfinite(sc.optimal) or sc.optimal < 0:
            raise InputError(where, f"the optimal cost must be a finite number >= 0, got {sc.optimal:g}")


def run_voxelbench(map_path: str, scen_path: str, limit: int | None = None, stride: int = 1,
                   on_result: Callable[[dict], None] | None = None) -> dict:
    """Solve every ``stride``-th scenario (at most ``limit``) and check it against the listed optimum.

    Returns ``{"map", "scenarios": [...], "summary": {...}}``; a scenario row has
    ``index, start, goal, cost, optimal, match, expanded, search_time_s``.
    """
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise InputError("--stride", f"must be an integer >= 1, got {stride!r}")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 0):
        raise InputError("--limit", f"must be an integer >= 0, got {limit!r}")
    t0 = time.perf_counter()
    vmap = read_3dmap(map_path)
    scens = read_3dscen(scen_path)
    load_s = time.perf_counter() - t0
    check_scenarios(vmap, scens, str(scen_path))
    scens = scens[::stride]
    if limit is not None:
        scens = scens[:limit]
    grid = VoxelGrid(np.zeros(3), np.ones(3), vmap.shape)
    blocked = grid.new_padded(np.uint8, 0, border=1)
    VoxelGrid.interior(blocked)[:] = vmap.blocked
    space = GridSearchSpace(grid, blocked)
    warm_s = warm_up()
    rows: list[dict[str, Any]] = []
    for sc in scens:
        out = space.search(sc.start, sc.goal)
        match = bool(np.isfinite(out.cost) and abs(out.cost - sc.optimal) <= MATCH_RTOL * sc.optimal)
        row = {"index": sc.index, "line": sc.line, "start": list(sc.start), "goal": list(sc.goal),
               "cost": out.cost if np.isfinite(out.cost) else None, "optimal": sc.optimal,
               "match": match, "expanded": out.expanded, "search_time_s": out.search_time_s}
        rows.append(row)
        if on_result:
            on_result(row)
    total = float(sum(float(r["search_time_s"]) for r in rows))
    exp = int(sum(int(r["expanded"]) for r in rows))
    summary = {"scenarios": len(rows), "mismatches": sum(not r["match"] for r in rows),
               "total_search_s": total, "expanded": exp, "exp_per_s": exp / total if total > 0 else 0.0,
               "map_load_s": load_s, "warm_up_s": warm_s}
    return {"map": str(map_path), "scenarios": rows, "summary": summary}
