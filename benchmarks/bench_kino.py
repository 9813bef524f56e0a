"""Issue #14's targets: the kinodynamic FT-A* against A*, the improved FT-A* and OMPL's kinodynamic RRT*.

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_kino.py [--rows clutter,paper,robust]
[--seeds 20] [--ompl-time 30] [--jobs 2] [--out out/bench_kino.json] [--plot docs/img/kino-robustness.png]``

* ``clutter``: generated worlds (``ftastar generate`` defaults, 120 x 120 x 60 m) with 40 and 80
  obstacles, seeds 500..: ``hybrid-ft-astar`` success >= 95 % / >= 80 %, at least
  ``ompl-kino:RRTstar``'s (``--ompl-time`` s budget) on the same worlds, median length <= 1.15 x A*'s
  where both succeed.  *Success* for a planner that claims flyable paths means found AND re-checked by
  :func:`ftastar.path.verify.check_flyable` (dense point samples outside the inflated obstacles,
  curvature and pitch within the profile the planner reports, 2 % tolerance); A*'s grid path only
  has to be found.
* ``paper``: paper-6/8/10, ``hybrid-ft-astar`` warm (a second plan in one process) <= 2 s, length
  within 2 % of the improved FT-A*'s, clearance at least as large.
* ``robust``: the robustness study of docs/sweeps.md (10 to 160 obstacles) with the kinodynamic
  planners on the same worlds (generator seeds 0.., as examples/robustness.yaml): success vs clutter, one
  figure (``--plot``).

Every run is its own child process (OMPL's seed is honoured only in a fresh process), ``--jobs`` at
a time.  A missed target prints ``FAIL`` with the measured number.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROWS = ("clutter", "paper", "robust")
KINO = ("hybrid-ft-astar", "improved-ft-astar", "ompl-kino:RRTstar")


def _one(task: tuple[str, Any, str, dict]) -> dict:
    """Plan one (world, planner) in this (fresh) process; a JSON-able row."""
    kind, key, planner, params = task
    from ftastar.experiments.generator import GeneratorParams, generate_scenario
    from ftastar.path.verify import check_flyable
    from ftastar.pipeline import prepare, run

    sc = generate_scenario(GeneratorParams(obstacles=key[0]), key[1]) if kind == "gen" else key
    setup = prepare(sc)
    t0 = time.perf_counter()
    r, m = run(setup, planner, dict(params))
    wall = time.perf_counter() - t0
    row = {"world": key, "planner": planner, "status": r.status, "found": r.found, "time_s": wall,
           "length_m": r.length_m if r.found else None, "expanded": r.expanded_nodes,
           "min_clearance_m": m.get("min_clearance_m"), "message": r.message[:200]}
    if r.found and planner != "astar":
        rho = r.stats.get("turning_radius_m", setup.limits.turning_radius_m)
        pitch = math.radians(r.stats.get("pitch_limit_deg", math.degrees(setup.limits.max_pitch_rad)))
        chk = check_flyable(setup.world, r.samples, rho, pitch)
        row.update(flyable=chk.ok, check=chk.message, speed_m_s=r.stats.get("planned_speed_m_s"))
    row["success"] = bool(r.found and row.get("flyable", True))
    return row


def _run_all(tasks: list, jobs: int) -> list[dict]:
    out = []
    with ProcessPoolExecutor(max_workers=jobs, max_tasks_per_child=1) as ex:
        for i, row in enumerate(ex.map(_one, tasks), 1):
            out.append(row)
            print(f"  [{i}/{len(tasks)}] {row['world']} {row['planner']}: {row['status']}"
                  f"{'' if row['success'] or not row['found'] else ' (NOT flyable: ' + str(row.get('check')) + ')'}"
                  f" {row['time_s']:.1f} s", file=sys.stderr, flush=True)
    return out


def _mark(ok: bool) -> str:
    return "pass" if ok else "FAIL"


def clutter_rows(seeds: list[int], ompl_time: float, jobs: int,
                 only: list[str] | None = None) -> tuple[list[dict], list[str]]:
    planners = ["astar", "hybrid-ft-astar", "improved-ft-astar", "ompl-kino:RRTstar"]
    if only:  # A* always: the length ratios are against it
        planners = ["astar", *[p for p in planners[1:] if p in only]]
    params = {"ompl-kino:RRTstar": {"max_time_s": ompl_time}}
    tasks = [("gen", (n, s), p, params.get(p, {})) for n in (40, 80) for s in seeds for p in planners]
    rows = _run_all(tasks, jobs)
    lines = ["| obstacles | planner | success | median time s | median length / A* (both succeed) |",
             "|---|---|---|---|---|"]
    verdict = []
    for n, need in ((40, 0.95), (80, 0.80)):
        by = {p: {r["world"][1]: r for r in rows if r["world"][0] == n and r["planner"] == p} for p in planners}
        rate = {p: sum(r["success"] for r in by[p].values()) / len(seeds) for p in planners}
        for p in planners:
            ratios = [by[p][s]["length_m"] / by["astar"][s]["length_m"] for s in seeds
                      if by[p][s]["success"] and by["astar"][s]["success"]]
            med = statistics.median(ratios) if ratios else float("nan")
            tmed = statistics.median(r["time_s"] for r in by[p].values())
            lines.append(f"| {n} | {p} | {rate[p]:.0%} | {tmed:.2f} | {med:.3f} |")
            if p == "hybrid-ft-astar" and "ompl-kino:RRTstar" in planners:
                verdict.append(f"{n} obstacles: hybrid success {rate[p]:.0%} (target >= {need:.0%}) "
                               f"{_mark(rate[p] >= need)}; vs ompl-kino:RRTstar {rate['ompl-kino:RRTstar']:.0%} "
                               f"{_mark(rate[p] >= rate['ompl-kino:RRTstar'])}; median length/A* {med:.3f} "
                               f"(target <= 1.15) {_mark(med <= 1.15)}")
    return rows, [*lines, "", *verdict]


PAPER_CHILD = r"""
import json, sys, time
from ftastar.pipeline import prepare, run
sc = sys.argv[1]
s = prepare(sc)
imp, mi = run(s, "improved-ft-astar")
t = time.perf_counter(); h1, m1 = run(s, "hybrid-ft-astar"); cold = time.perf_counter() - t
t = time.perf_counter(); h2, m2 = run(s, "hybrid-ft-astar"); warm = time.perf_counter() - t
print(json.dumps({"scenario": sc, "cold_s": cold, "warm_s": warm, "found": h2.found, "length_m": h2.length_m,
                  "clearance_m": m2["min_clearance_m"], "improved_length_m": imp.length_m,
                  "improved_clearance_m": mi["min_clearance_m"], "expanded": h2.expanded_nodes,
                  "holonomic_s": h2.stats.get("holonomic_build_s")}))
"""


def paper_rows() -> tuple[list[dict], list[str]]:
    import subprocess

    rows = []
    lines = ["| scenario | hybrid warm s (<= 2) | cold s | length m | improved m | ratio (<= 1.02) | clearance m | "
             "improved clearance m (>=) |", "|---|---|---|---|---|---|---|---|"]
    for sc in ("paper-6", "paper-8", "paper-10"):
        out = subprocess.run([sys.executable, "-c", PAPER_CHILD, sc], capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        ratio = r["length_m"] / r["improved_length_m"]
        lines.append(f"| {sc} | {r['warm_s']:.2f} {_mark(r['warm_s'] <= 2)} | {r['cold_s']:.2f} | {r['length_m']:.1f} "
                     f"| {r['improved_length_m']:.1f} | {ratio:.3f} {_mark(ratio <= 1.02)} | {r['clearance_m']:.1f} | "
                     f"{r['improved_clearance_m']:.1f} {_mark(r['clearance_m'] >= r['improved_clearance_m'])} |")
    return rows, lines


def robust_rows(seeds: list[int], ompl_time: float, jobs: int, plot: str | None) -> tuple[list[dict], list[str]]:
    levels = (10, 20, 40, 80, 160)
    planners = ["astar", "hybrid-ft-astar", "improved-ft-astar", "ompl-kino:RRTstar"]
    params = {"ompl-kino:RRTstar": {"max_time_s": ompl_time}}
    tasks = [("gen", (n, s), p, params.get(p, {})) for n in levels for s in seeds for p in planners]
    rows = _run_all(tasks, jobs)
    rate = {p: [sum(r["success"] for r in rows if r["planner"] == p and r["world"][0] == n) / len(seeds)
                for n in levels] for p in planners}
    lines = ["| planner | " + " | ".join(f"{n} obstacles" for n in levels) + " |",
             "|---|" + "---|" * len(levels)]
    lines += [f"| {p} | " + " | ".join(f"{x:.0%}" for x in rate[p]) + " |" for p in planners]
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for p in planners:
            ax.plot(levels, [100 * x for x in rate[p]], marker="o", label=p + (" (grid path, not flyable)"
                                                                              if p == "astar" else ""))
        ax.set_xscale("log")
        ax.set_xticks(levels, [str(n) for n in levels])
        ax.set_xlabel("obstacles in a 120 x 120 x 60 m world")
        ax.set_ylabel("success, % (flyable paths re-checked)")
        ax.set_ylim(-3, 103)
        ax.set_title(f"Success vs clutter, {len(seeds)} worlds per level (OMPL {ompl_time:g} s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        Path(plot).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(plot, dpi=120)
        lines.append(f"\nfigure: {plot}")
    return rows, lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default="clutter,paper", help=f"comma list of {', '.join(ROWS)}")
    ap.add_argument("--seeds", type=int, default=20, help="worlds per obstacle count (clutter)")
    ap.add_argument("--robust-seeds", type=int, default=10, help="worlds per obstacle count (robust)")
    ap.add_argument("--ompl-time", type=float, default=30.0, help="OMPL budget, seconds")
    ap.add_argument("--robust-ompl-time", type=float, default=10.0, help="OMPL budget in the robustness study")
    ap.add_argument("--planners", default=None,
                    help=f"clutter row: comma list of {', '.join(KINO)} (default all; A* always runs)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="out/bench_kino.json")
    ap.add_argument("--plot", default="docs/img/kino-robustness.png")
    a = ap.parse_args(argv)
    rows = [r.strip() for r in a.rows.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad:
        ap.error(f"--rows: unknown {bad}; choose from {', '.join(ROWS)}")
    seeds = list(range(500, 500 + a.seeds))
    result: dict[str, Any] = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    report = []
    if "paper" in rows:
        result["paper"], lines = paper_rows()
        report += ["## paper-6/8/10", *lines, ""]
    if "clutter" in rows:
        only = [p.strip() for p in a.planners.split(",")] if a.planners else None
        if only and any(p not in KINO for p in only):
            ap.error(f"--planners: choose from {', '.join(KINO)}")
        result["clutter"], lines = clutter_rows(seeds, a.ompl_time, a.jobs, only)
        report += [f"## clutter ({a.seeds} worlds per count, OMPL {a.ompl_time:g} s)", *lines, ""]
    if "robust" in rows:
        result["robust"], lines = robust_rows(list(range(a.robust_seeds)), a.robust_ompl_time, a.jobs,
                                              a.plot)
        report += [f"## robustness ({a.robust_seeds} worlds per count)", *lines, ""]
    print("\n".join(report))
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
