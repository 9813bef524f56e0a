"""Replan latency after map updates: incremental (D* Lite) against from scratch, on the same updates.

usage: .venv/bin/python benchmarks/bench_replan.py [--quick] [--scenario paper-10] [--planner improved-ft-astar]
       [--param KEY=VALUE ...] [--replans 50] [--every-m 10] [--seed 0]

The vehicle flies the current plan; every ``--every-m`` metres a new obstacle (a sphere or box of
5-15 m, seeded) appears on the route 30-80 m ahead (what a forward-looking sonar would reveal); the
map is updated per block (``apply_map_change``) and both replanners replan from the vehicle's pose
(position and heading) on the same world: the incremental one first (it pays for the field blocks
the update reset; the from-scratch one then finds them filled, so the speed-up is if anything
understated).  Prints a markdown table (latency p50 / p95 / max; the search, pruning and smoothing
parts of it; expansions, update time, speed-up) and the peak RSS.  ``--quick``: 6 replans (a smoke test).
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import time

import numpy as np

from ftastar.pipeline import prepare
from ftastar.planners.replan import Replanner
from ftastar.world.obstacles import obstacle_from_spec
from ftastar.world.update import apply_map_change, change_box_of


def _value(text: str):
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def new_obstacle(rng: np.random.Generator, route: np.ndarray, k: int, step_m: float, world, vehicle_m: np.ndarray):
    """A seeded sphere or box of 5-15 m centred near the route 30-80 m ahead of sample k (None if none fits)."""
    for _ in range(20):
        ahead = int(rng.uniform(30.0, 80.0) / step_m)
        if k + ahead >= len(route) - int(20.0 / step_m):
            return None
        c = route[k + ahead] + rng.normal(0.0, 2.0, 3)
        size = float(rng.uniform(5.0, 15.0))
        if rng.random() < 0.5:
            spec = {"type": "sphere", "center": c.tolist(), "radius": size / 2}
        else:
            half = rng.uniform(0.5, 1.0, 3) * size / 2
            spec = {"type": "box", "min": (c - half).tolist(), "max": (c + half).tolist()}
        ob = obstacle_from_spec(spec)
        keep_clear = np.vstack([vehicle_m, route[-1]])
        if np.all(ob.signed_distance(keep_clear[:, 0], keep_clear[:, 1], keep_clear[:, 2])
                  > world.inflation_m + 10.0):
            return ob
    return None


def pct(x, q):
    return float(np.percentile(np.asarray(x, dtype=float), q)) if len(x) else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-10")
    ap.add_argument("--planner", default="improved-ft-astar")
    ap.add_argument("--param", action="append", default=[], help="planner parameter KEY=VALUE")
    ap.add_argument("--replans", type=int, default=50)
    ap.add_argument("--every-m", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--budget-s", type=float, default=60.0)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    n_replans = 6 if args.quick else args.replans
    params = {k: _value(v) for k, v in (p.split("=", 1) for p in args.param)}
    rng = np.random.default_rng(args.seed)
    setup = prepare(args.scenario)
    world = setup.world
    inc = Replanner(setup, args.planner, params, incremental=True, budget_s=args.budget_s)
    scratch = Replanner(setup, args.planner, params, incremental=False, budget_s=args.budget_s)
    t0 = time.perf_counter()
    first = inc.replan(setup.problem.start_m, setup.problem.start_heading_rad)
    t_first = time.perf_counter() - t0
    if not first.found:
        print(f"the first plan failed: {first.message}", file=sys.stderr)
        return 1
    route, heading = first.samples, first.headings_rad
    assert heading is not None
    step_m = float(np.median(np.linalg.norm(np.diff(route, axis=0), axis=1)))
    rows: dict[str, list] = {k: [] for k in ("inc", "scr", "inc_exp", "scr_exp", "upd", "inc_search", "scr_search",
                                             "inc_prune", "scr_prune", "inc_smooth", "scr_smooth", "same_cost")}
    k = 0
    fails = 0
    while len(rows["inc"]) < n_replans:
        k += int(args.every_m / step_m)
        if k >= len(route) - 2:
            break
        pos, hd = route[k], float(heading[k])
        ob = new_obstacle(rng, route, k, step_m, world, pos)
        if ob is None:
            break
        world.obstacles.append(ob)
        change = apply_map_change(world, *change_box_of([ob]))
        a = inc.replan(pos, hd, change)
        b = scratch.replan(pos, hd, change)
        rows["upd"].append(change.time_s)
        rows["inc"].append(a.stats["replan_time_s"])
        rows["scr"].append(b.stats["replan_time_s"])
        rows["inc_exp"].append(a.stats["expansions"])
        rows["scr_exp"].append(b.stats["expansions"])
        rows["inc_search"].append(a.stats["search_time_s"])
        rows["scr_search"].append(b.stats["search_time_s"])
        for tag, r in (("inc", a), ("scr", b)):
            rows[f"{tag}_prune"].append(r.stats.get("prune_s", float("nan")))
            rows[f"{tag}_smooth"].append(r.stats.get("smooth_s", float("nan")))
        ca, cb = a.stats.get("grid_cost", float("nan")), b.stats.get("grid_cost", float("nan"))
        rows["same_cost"].append(bool(abs(ca - cb) <= 1e-9 * max(1.0, abs(cb))) if np.isfinite(cb) else ca == cb)
        res = a if a.found else b
        if not res.found:
            fails += 1
            continue  # keep flying the old route (a real vehicle would hold); the next update comes anyway
        route, heading = res.samples, res.headings_rad
        k = 0
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    n = len(rows["inc"])
    print(f"# {args.scenario}, {args.planner} {params or ''}: {n} replans, an obstacle every {args.every_m:g} m "
          f"(seed {args.seed}); first plan {t_first:.2f} s; incremental: {first.stats.get('incremental')} "
          f"({first.stats.get('incremental_fallback') or first.stats.get('replan_search')})")
    print()
    print("| | p50 | p95 | max |")
    print("|---|---|---|---|")
    for name, key in (("replan, incremental (s)", "inc"), ("replan, from scratch (s)", "scr"),
                      ("search, incremental (s)", "inc_search"), ("search, from scratch (s)", "scr_search"),
                      ("pruning, incremental (s)", "inc_prune"), ("pruning, from scratch (s)", "scr_prune"),
                      ("smoothing, incremental (s)", "inc_smooth"), ("smoothing, from scratch (s)", "scr_smooth"),
                      ("map update (s)", "upd"), ("expansions, incremental", "inc_exp"),
                      ("expansions, from scratch", "scr_exp")):
        v = rows[key]
        print(f"| {name} | {pct(v, 50):.4g} | {pct(v, 95):.4g} | {max(v) if v else float('nan'):.4g} |")
    ratio = np.asarray(rows["scr"]) / np.maximum(np.asarray(rows["inc"]), 1e-12)
    print()
    print(f"speed-up (from scratch / incremental, per replan): median {pct(ratio, 50):.2f}x; "
          f"p95 ratio {pct(rows['scr'], 95) / max(pct(rows['inc'], 95), 1e-12):.2f}x; "
          f"equal grid cost in {sum(rows['same_cost'])}/{n}; replans without a path {fails}; "
          f"peak RSS {rss_mb:.0f} MB")
    ok = math.isfinite(pct(rows["inc"], 95))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
