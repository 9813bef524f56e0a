"""Goal regions on paper-6/8/10: plan to the region, fly in, stop and hold; one table per scenario x planner.

usage: .venv/bin/python benchmarks/bench_goal_region.py [--scenarios paper-6 ...] [--planners astar ...]
Scenarios are examples/<name>-goal-region.yaml (a sphere of radius 15 m round the paper's goal).
Prints a markdown table (copy it into docs/goal-regions.md with the command).  The issue's target:
the vehicle ends inside, heading variance after arrival < 1 deg^2.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ftastar.pipeline import prepare, run
from ftastar.vehicle.report import fly_plan
from ftastar.world.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def one(scenario: str, planner: str) -> dict:
    """Plan and fly one scenario with one planner; the numbers of the table row."""
    setup = prepare(load_scenario(ROOT / "examples" / f"{scenario}-goal-region.yaml"))
    t0 = time.perf_counter()
    res, metrics = run(setup, planner)
    plan_s = time.perf_counter() - t0
    row = {"scenario": scenario, "planner": planner, "status": res.status, "plan_s": plan_s,
           "length_m": metrics["length_m"], "expanded": res.expanded_nodes,
           "goal_reached_m": res.stats.get("goal_reached_m")}
    if res.found:
        tr = fly_plan(setup, res, record_every=5)
        row.update(tr.to_dict())
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["paper-6", "paper-8", "paper-10"])
    ap.add_argument("--planners", nargs="+", default=["astar", "improved-ft-astar"])
    args = ap.parse_args()
    print("| scenario | planner | plan s | length m | ends at | reached | in region | time to region s "
          "| heading var deg^2 | position var m^2 | final distance to settle point m |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for sc in args.scenarios:
        for pl in args.planners:
            r = one(sc, pl)
            end = r.get("goal_reached_m")
            end_s = "(" + ", ".join(f"{v:.1f}" for v in end) + ")" if end else "-"

            def f(k, nd=2, r=r):
                v = r.get(k)
                return "-" if v is None else (f"{v:.{nd}f}" if isinstance(v, float) else str(v))

            def g(k, r=r):
                v = r.get(k)
                return "-" if v is None else f"{v:.3g}"

            print(f"| {sc} | {pl} | {r['plan_s']:.1f} | {f('length_m', 1)} | {end_s} | {f('reached_goal')} "
                  f"| {f('arrived_in_region')} | {f('time_to_region_s', 1)} | {g('heading_var_after_arrival_deg2')} "
                  f"| {g('position_var_after_arrival_m2')} | {f('final_distance_to_settle_m', 2)} |", flush=True)


if __name__ == "__main__":
    main()
