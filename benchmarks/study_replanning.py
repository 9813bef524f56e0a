"""The replanning study of docs/replanning.md (issue #16): generated worlds whose prior map is wrong.

Each world is generated (seeded), then its prior loses a share of the obstacles and has another share
shifted (``ftastar.experiments.map_error``). The vehicle flies it twice against the truth: blind (the
prior plan, no sensing) and with the sonar and replanning on. Prints one table and writes one JSON line
per world.

    python benchmarks/study_replanning.py                      # 200 worlds, 2 processes
    python benchmarks/study_replanning.py --worlds 20 --quick  # a smoke run
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from multiprocessing import Pool

import numpy as np
import yaml

GEN = dict(size=[150.0, 150.0, 60.0], obstacles=30, size_range=[6.0, 20.0])
ERR = dict(drop_fraction=0.3, shift_fraction=0.1, shift_m=10.0)


def one_world(args: tuple) -> dict:
    seed, planner, gen, err, incremental = args
    from ftastar.experiments.map_error import MapErrorSpec, apply_map_error
    from ftastar.world.truth import build_truth_world, map_errors

    from ftastar.autonomy import ReplanSettings, fly_with_replanning
    from ftastar.errors import InputError
    from ftastar.experiments.generator import generate, scenario_yaml
    from ftastar.pipeline import prepare
    from ftastar.world.scenario import scenario_from_dict

    t0 = time.perf_counter()
    g = generate({**gen, "check": "astar"}, seed)
    row: dict = {"seed": seed, "planner": planner}
    if g.meta.get("feasible") is False:
        row["status"] = "infeasible world"
        return row
    d = yaml.safe_load(scenario_yaml(g.scenario))
    try:
        d2, _report = apply_map_error(d, MapErrorSpec(**err), seed)
    except InputError as e:
        row["status"] = f"map error not applicable: {e}"
        return row
    sc = scenario_from_dict(d2)
    row["map_errors"] = {k: v for k, v in map_errors(sc).items() if k.startswith("n_")}
    for mode in ("blind", "replan"):
        setup = prepare(sc)
        truth = build_truth_world(sc)
        f = fly_with_replanning(setup, truth, ReplanSettings(replan=mode == "replan", planner=planner,
                                                             incremental=incremental, seed=seed))
        o = f.to_dict()
        row[mode] = {k: o[k] for k in ("reached_goal", "reason", "collided", "min_clearance_flown_m", "replans",
                                       "replan_time_s", "distance_flown_m", "time_to_goal_s", "pings")}
        row[mode]["replan_times"] = [float(x) for x in f.replan_times_s()]
        row[mode]["prior_length_m"] = float(np.sum(np.linalg.norm(np.diff(f.prior_plan.samples, axis=0), axis=1))) \
            if f.prior_plan.found else None
    row["status"] = "ok"
    row["wall_s"] = time.perf_counter() - t0
    return row


def table(rows: list[dict]) -> str:
    ok = [r for r in rows if r.get("status") == "ok"]
    lines = [f"worlds: {len(rows)} generated, {len(ok)} flown "
             f"({len(rows) - len(ok)} skipped: {sorted({r['status'] for r in rows if r.get('status') != 'ok'})})",
             "| mode | reached goal | collided with the truth | replans (mean / max) | replan time p50 / p95 / max (s) |",
             "|---|---|---|---|---|"]
    for mode in ("blind", "replan"):
        R = [r[mode] for r in ok]
        if not R:
            continue
        reach = sum(x["reached_goal"] for x in R)
        col = sum(x["collided"] for x in R)
        rp = [x["replans"] for x in R]
        times = np.concatenate([np.asarray(x["replan_times"]) for x in R]) if R else np.zeros(0)
        tt = (f"{np.percentile(times, 50):.3f} / {np.percentile(times, 95):.3f} / {times.max():.3f}"
              if len(times) else "-")
        lines.append(f"| {mode} | {reach}/{len(R)} ({100 * reach / len(R):.1f} %) | {col}/{len(R)} "
                     f"({100 * col / len(R):.1f} %) | {np.mean(rp):.2f} / {max(rp)} | {tt} |")
    fails = [(r["seed"], r["replan"]["reason"]) for r in ok if not r["replan"]["reached_goal"]]
    if fails:
        lines.append(f"replanning failures (seed, reason): {fails[:20]}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=200)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--planner", default="improved-ft-astar")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--from-scratch", action="store_true", help="replan with fresh searches (not D* Lite)")
    ap.add_argument("--out", default="out/study-replanning.jsonl")
    ap.add_argument("--quick", action="store_true", help="smaller worlds (100 x 100 x 40 m, 15 obstacles)")
    a = ap.parse_args(argv)
    gen = dict(GEN)
    if a.quick:
        gen.update(size=[100.0, 100.0, 40.0], obstacles=15)
    tasks = [(s, a.planner, gen, ERR, not a.from_scratch) for s in range(a.seed0, a.seed0 + a.worlds)]
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    rows = []
    t0 = time.perf_counter()
    with Pool(a.workers) as pool, open(a.out, "w") as fh:
        for i, row in enumerate(pool.imap_unordered(one_world, tasks)):
            rows.append(row)
            fh.write(json.dumps(row) + "\n")
            fh.flush()
            print(f"\r{i + 1}/{len(tasks)} worlds   {time.perf_counter() - t0:6.0f} s", end="", file=sys.stderr)
    print(file=sys.stderr)
    rows.sort(key=lambda r: r["seed"])
    print(f"generator {gen}, map error {ERR}, planner {a.planner}, "
          f"{'from scratch' if a.from_scratch else 'D* Lite'}; {time.perf_counter() - t0:.0f} s")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
