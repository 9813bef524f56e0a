"""The replanning study of docs/replanning.md (issue #16): blind vs replanning flights on wrong prior maps.

The worlds and runs are the sweep of ``examples/sweep-replanning.yaml`` (generated worlds whose prior
misses 30 % of the obstacles and has 10 % shifted by 10 m; every world flown blind and with the sonar
and replanning on, against its truth). This script runs that sweep (``--run``) and prints the table
from its results database.

    python benchmarks/study_replanning.py --run --db out/replanning.sqlite      # 200 worlds x 2 flights
    python benchmarks/study_replanning.py --db out/replanning.sqlite            # the table only
    python benchmarks/study_replanning.py --run --spec my-spec.yaml --db out/x.sqlite
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def rows_of(db: str) -> list[dict]:
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    out = []
    for planner, status, found, metrics, seed, name, wall in con.execute(
            "SELECT planner, status, found, metrics, seed, scenario_name, run_wall_s FROM runs"):
        out.append({"planner": planner, "status": status, "found": found, "seed": seed, "scenario": name,
                    "wall_s": wall, "m": json.loads(metrics) if metrics else {}})
    return out


def table(rows: list[dict]) -> str:
    lines = ["| flight | worlds | reached goal | collided with the truth | replans per world (mean / max) | "
             "replan time p50 / p95 / max (s) | wall per world (s, median) | back-offs | chart obstacles refuted "
             "(of them charted right) |", "|---|---|---|---|---|---|---|---|---|"]
    fails: dict[str, Counter] = {}
    for label in sorted({r["planner"] for r in rows}):
        R = [r for r in rows if r["planner"] == label]
        flown = [r for r in R if "reached_goal" in r["m"]]
        if not flown:
            lines.append(f"| {label} | {len(R)} | (no flights: {Counter(r['status'] for r in R)}) | | | | |")
            continue
        reach = sum(bool(r["m"]["reached_goal"]) for r in flown)
        col = sum(bool(r["m"]["collided"]) for r in flown)
        rp = [int(r["m"]["replans"]) for r in flown]
        times = np.concatenate([np.asarray(r["m"].get("replan_times_s") or [], dtype=float) for r in flown])
        tt = (f"{np.percentile(times, 50):.3f} / {np.percentile(times, 95):.3f} / {times.max():.3f}"
              if len(times) else "-")
        wall = np.median([r["wall_s"] or 0.0 for r in flown])
        backs = sum(int(r["m"].get("back_offs") or 0) for r in flown)
        refuted = sum(int(r["m"].get("refuted") or 0) for r in flown)
        right = sum(int(r["m"].get("refuted_correct") or 0) for r in flown)
        lines.append(f"| {label} | {len(flown)} | {reach} ({100 * reach / len(flown):.1f} %) | {col} "
                     f"({100 * col / len(flown):.1f} %) | {np.mean(rp):.2f} / {max(rp)} | {tt} | {wall:.1f} | "
                     f"{backs} | {refuted} ({right}) |")
        fails[label] = Counter(str(r["m"].get("reason", "")).split(":")[0] for r in flown if not r["m"]["reached_goal"])
        other = [r for r in R if "reached_goal" not in r["m"]]
        if other:
            fails[label].update(f"not flown: {r['status']}" for r in other)
    for label, c in fails.items():
        if c:
            lines.append(f"{label} failures by reason: " + ", ".join(f"{k} {v}" for k, v in c.most_common()))
    return "\n".join(lines)


CSV_COLUMNS = ("scenario", "flight", "reached_goal", "collided", "replans", "back_offs", "refuted",
               "refuted_charted_right", "min_clearance_flown_m", "wall_s", "reason")


def write_csv(rows: list[dict], path: str) -> None:
    """One line per flight (the per-world table of docs/data/replanning-study-session*.csv)."""
    import csv

    def num(v, nd=3):
        return "" if v is None else round(float(v), nd)

    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in sorted(rows, key=lambda r: (int(str(r["scenario"]).rsplit("-s", 1)[-1]) if str(r["scenario"]).rsplit(
                "-s", 1)[-1].isdigit() else 0, r["scenario"], r["planner"])):
            m = r["m"]
            w.writerow([r["scenario"], r["planner"], int(bool(m.get("reached_goal"))), int(bool(m.get("collided"))),
                        int(m.get("replans") or 0), int(m.get("back_offs") or 0), int(m.get("refuted") or 0),
                        int(m.get("refuted_correct") or 0), num(m.get("min_clearance_flown_m")), num(r["wall_s"], 1),
                        str(m.get("reason", r["status"]))])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", default="out/replanning.sqlite", help="results database of the sweep")
    ap.add_argument("--spec", default=str(ROOT / "examples" / "sweep-replanning.yaml"), help="sweep spec")
    ap.add_argument("--run", action="store_true", help="run (or resume) the sweep first")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--csv", help="also write one line per flight to this CSV file")
    a = ap.parse_args(argv)
    if a.run:
        Path(a.db).parent.mkdir(parents=True, exist_ok=True)
        cmd = [sys.executable, "-m", "ftastar.cli.main", "sweep", a.spec, "--db", a.db, "--workers", str(a.workers)]
        print("$ " + " ".join(cmd), flush=True)
        rc = subprocess.call(cmd)
        if rc not in (0, 3):
            return rc
    rows = rows_of(a.db)
    print(table(rows))
    if a.csv:
        write_csv(rows, a.csv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
