"""A* speed and memory: against the compiled C++ yardstick, pathfinding3d and networkx, in one run.

usage: .venv/bin/python benchmarks/bench_astar.py [--quick] [--peers-only]
Prints markdown tables (copy them into docs/benchmarks.md with the command).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
VOX = SHARED / "benchmarks" / "voxel3d"
PY = sys.executable


def yardstick(name, limit, stride):
    out = subprocess.run([str(SHARED / "tools/astar-ref/run.sh"), str(VOX / f"{name}.3dmap"),
                          str(VOX / f"{name}.3dmap.3dscen"), str(limit), str(stride)], capture_output=True, text=True)
    m = re.search(r"SUMMARY scenarios=(\d+) mismatches=(\d+) total_search_s=([\d.]+) expanded=(\d+)", out.stdout)
    return {"scenarios": int(m[1]), "mismatches": int(m[2]), "total_search_s": float(m[3]), "expanded": int(m[4])}


def ours(name, limit, stride):
    out = subprocess.run([PY, "-m", "ftastar.cli.main", "voxelbench", str(VOX / f"{name}.3dmap"),
                          str(VOX / f"{name}.3dmap.3dscen"), "--limit", str(limit), "--stride", str(stride), "--json"],
                         capture_output=True, text=True)
    return json.loads(out.stdout)["summary"]


def first_query_latency():
    """Fresh process: imports + (cached) kernel load + one query on a small grid, map loading excluded."""
    code = ("import time; t0=time.perf_counter(); import numpy as np; from ftastar.world.grid import VoxelGrid;"
            "from ftastar.search import GridSearchSpace; g=VoxelGrid((0,0,0),(1,1,1),(50,50,50));"
            "b=g.new_padded(np.uint8,0,border=1); s=GridSearchSpace(g,b); r=s.search((0,0,0),(49,49,49));"
            "print(time.perf_counter()-t0)")
    subprocess.run([PY, "-c", code], capture_output=True)  # make sure the cache exists
    t0 = time.perf_counter()
    r = subprocess.run([PY, "-c", code], capture_output=True, text=True)
    return time.perf_counter() - t0, float(r.stdout.strip())


_RSS_WRAPPER = (
    "import json, resource, runpy, sys\n"
    "sys.argv = ['ftastar'] + sys.argv[1:]\n"
    "try:\n"
    "    runpy.run_module('ftastar.cli.main', run_name='__main__')\n"
    "except SystemExit:\n"
    "    pass\n"
    "print(json.dumps({'maxrss_kib': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}), file=sys.stderr)\n"
)


def plan_rss(scenario, planner):
    """Peak RSS (MiB) of one whole `ftastar plan` process (its own getrusage), and its JSON."""
    r = subprocess.run([PY, "-c", _RSS_WRAPPER, "plan", scenario, "--planner", planner, "--json"],
                       capture_output=True, text=True)
    rss = json.loads(r.stderr.strip().splitlines()[-1])["maxrss_kib"] / 1024
    return rss, json.loads(r.stdout)


def peers_100(seed=0):
    """Same 100^3 grid and query for our A*, pathfinding3d and networkx.astar_path."""
    import networkx as nx
    from pathfinding3d.core.diagonal_movement import DiagonalMovement
    from pathfinding3d.core.grid import Grid
    from pathfinding3d.finder.a_star import AStarFinder

    from ftastar.search import GridSearchSpace
    from ftastar.world.grid import VoxelGrid

    n = 100
    rng = np.random.default_rng(seed)
    blocked = np.zeros((n, n, n), bool)
    for _ in range(40):  # random boxes
        c = rng.integers(5, n - 5, 3)
        h = rng.integers(2, 9, 3)
        blocked[c[0] - h[0]:c[0] + h[0], c[1] - h[1]:c[1] + h[1], c[2] - h[2]:c[2] + h[2]] = True
    blocked[:3, :3, :3] = blocked[-3:, -3:, -3:] = False
    s, t = (0, 0, 0), (n - 1, n - 1, n - 1)
    g = VoxelGrid((0, 0, 0), (1, 1, 1), blocked.shape)
    b = g.new_padded(np.uint8, 0, border=1)
    VoxelGrid.interior(b)[:] = blocked
    sp = GridSearchSpace(g, b)
    sp.search(s, t)
    t0 = time.perf_counter()
    o = sp.search(s, t)
    ours_s = time.perf_counter() - t0
    # pathfinding3d: matrix is 1 = walkable; ONLY_WHEN_NO_OBSTACLE forbids corner cutting
    grid = Grid(matrix=(~blocked).astype(int))
    t0 = time.perf_counter()
    path, _ = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle).find_path(
        grid.node(*s), grid.node(*t), grid)
    pf_s = time.perf_counter() - t0
    pf_len = float(np.linalg.norm(np.diff(np.array([p.identifier for p in path], float), axis=0), axis=1).sum())
    # networkx: the same graph (26-connected, bounding-box rule), built outside the timing
    G = nx.Graph()
    import itertools

    free = ~blocked
    for d in itertools.product((-1, 0, 1), repeat=3):
        if d <= (0, 0, 0):
            continue
        ok = free.copy()
        for c in itertools.product(*[(0, v) if v else (0,) for v in d]):
            src = tuple(slice(max(0, -c[a]), n - max(0, c[a])) for a in range(3))
            dst = tuple(slice(max(0, c[a]), n - max(0, -c[a])) for a in range(3))
            sh = np.zeros_like(free)
            sh[src] = free[dst]
            ok &= sh
        L = float(np.sqrt(sum(v * v for v in d)))
        for u in map(tuple, np.argwhere(ok)):
            G.add_edge(u, (u[0] + d[0], u[1] + d[1], u[2] + d[2]), weight=L)

    def h(a, b):
        x = sorted(abs(a[i] - b[i]) for i in range(3))
        return np.sqrt(3) * x[0] + np.sqrt(2) * (x[1] - x[0]) + (x[2] - x[1])

    t0 = time.perf_counter()
    p = nx.astar_path(G, s, t, heuristic=h, weight="weight")
    nx_s = time.perf_counter() - t0
    nx_len = float(np.linalg.norm(np.diff(np.array(p, float), axis=0), axis=1).sum())
    return {"ours_s": ours_s, "ours_len": o.cost, "pf3d_s": pf_s, "pf3d_len": pf_len, "nx_s": nx_s, "nx_len": nx_len}


def peers_random_queries(n_queries=8, seed=0):
    """Total time of several random free-to-free queries on the same 100^3 world: ours vs pathfinding3d."""
    from pathfinding3d.core.diagonal_movement import DiagonalMovement
    from pathfinding3d.core.grid import Grid
    from pathfinding3d.finder.a_star import AStarFinder

    from ftastar.search import GridSearchSpace
    from ftastar.world.grid import VoxelGrid

    n = 100
    rng = np.random.default_rng(seed)
    blocked = np.zeros((n, n, n), bool)
    for _ in range(40):
        c = rng.integers(5, n - 5, 3)
        h = rng.integers(2, 9, 3)
        blocked[c[0] - h[0]:c[0] + h[0], c[1] - h[1]:c[1] + h[1], c[2] - h[2]:c[2] + h[2]] = True
    g = VoxelGrid((0, 0, 0), (1, 1, 1), blocked.shape)
    b = g.new_padded(np.uint8, 0, border=1)
    VoxelGrid.interior(b)[:] = blocked
    sp = GridSearchSpace(g, b)
    free = np.argwhere(~blocked)
    pairs = [free[rng.integers(len(free), size=2)] for _ in range(n_queries)]
    sp.search(*pairs[0])
    ours = theirs = 0.0
    same = True
    for s, t in pairs:
        t0 = time.perf_counter()
        o = sp.search(s, t)
        ours += time.perf_counter() - t0
        grid = Grid(matrix=(~blocked).astype(int))
        t0 = time.perf_counter()
        path, _ = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle).find_path(
            grid.node(*s), grid.node(*t), grid)
        theirs += time.perf_counter() - t0
        L = float(np.linalg.norm(np.diff(np.array([p.identifier for p in path], float), axis=0), axis=1).sum())
        same &= abs(L - o.cost) < 1e-6
    return ours, theirs, same


def main():
    quick = "--quick" in sys.argv
    if "--peers-only" in sys.argv:
        o, t, same = peers_random_queries()
        print(f"8 random queries on the 100^3 world: ours {o:.4f} s, pathfinding3d {t:.3f} s, "
              f"speed-up {t / o:.0f}x, same lengths: {same}")
        return
    print("## A* vs the compiled C++ yardstick (same run)\n")
    print("| map | scenarios | ours total_search_s (best) | C++ total_search_s (best) | ratio of the bests | ours mismatches "
          "| C++ mismatches |")
    print("|---|---|---|---|---|---|---|")
    # this 2-core machine's speed drifts by 30 % within minutes: the two run back to back, alternating,
    # ``repeat`` times, and the best of each is compared (the median ratio is shown too)
    repeat = 1 if quick else 3
    for name, limit, stride in [("DA1", 200, 50), ("BC1", 100 if quick else 200, 50)]:
        os_, cs_ = [], []
        for _ in range(repeat if name == "DA1" else 1):
            os_.append(ours(name, limit, stride))
            cs_.append(yardstick(name, limit, stride))
        o = min(os_, key=lambda r: r["total_search_s"])
        c = min(cs_, key=lambda r: r["total_search_s"])
        med = float(np.median([a["total_search_s"] / b["total_search_s"] for a, b in zip(os_, cs_)]))
        print(f"| {name} | {o['scenarios']} | {o['total_search_s']:.3f} | {c['total_search_s']:.3f} | "
              f"{o['total_search_s'] / c['total_search_s']:.2f} (median of pairs {med:.2f}, {len(os_)} pairs) | "
              f"{max(r['mismatches'] for r in os_)} | {max(r['mismatches'] for r in cs_)} |")
    wall, inner = first_query_latency()
    print(f"\nFresh process, first query (imports + cached kernel + one 50^3 query): {inner:.2f} s in-process, "
          f"{wall:.2f} s wall including interpreter start.\n")
    print("## Whole `ftastar plan` process on the paper conditions (400^3 voxels at 1 m)\n")
    print("| scenario | planner | peak RSS (MiB) | world build s | inflation s | search s | planner total s | length m | nodes |")
    print("|---|---|---|---|---|---|---|---|---|")
    for sc in ["paper-6"] + ([] if quick else ["paper-10"]):
        for pl in ["astar", "improved-ft-astar"]:
            rss, o = plan_rss(sc, pl)
            t = o["world_timings_s"]
            print(f"| {sc} | {pl} | {rss:.0f} | {t['world_total_s']:.2f} | {t['inflate_s']:.2f} | {o['search_time_s']:.3f} | "
                  f"{o['total_time_s']:.3f} | {o['length_m']:.1f} | {o['expanded_nodes']} |")
    print("\n## 100^3 random-box world, one corner-to-corner query, same rules\n")
    r = peers_100()
    print("| implementation | time s | path length | speed-up of ours |")
    print("|---|---|---|---|")
    print(f"| ftastar (numba) | {r['ours_s']:.4f} | {r['ours_len']:.3f} | 1 |")
    print(f"| pathfinding3d {''} | {r['pf3d_s']:.3f} | {r['pf3d_len']:.3f} | {r['pf3d_s'] / r['ours_s']:.0f}x |")
    print(f"| networkx astar_path | {r['nx_s']:.3f} | {r['nx_len']:.3f} | {r['nx_s'] / r['ours_s']:.0f}x |")
    o, t, same = peers_random_queries()
    print(f"\n8 random queries on the same world: ours {o:.4f} s, pathfinding3d {t:.3f} s, speed-up {t / o:.0f}x, "
          f"same lengths: {same}")


if __name__ == "__main__":
    main()
