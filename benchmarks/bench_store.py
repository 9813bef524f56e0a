"""Issue #13's performance targets: every target row measured and printed next to its target, pass or fail.

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_store.py [--rows paper,risk,da1,gen2000,10km,seabed]``

Each row is a child process (``os.wait4`` peak RSS and wall, as ``benchmarks/bench_scale.py``):

* ``paper``: ``ftastar plan paper-10 --planner P --json`` cold (best wall of ``--repeat``), for the
  improved FT-A* (<= 1.5 s, <= 400 MB) and A* (<= 600 MB); warm = a second plan in one process
  (:func:`ftastar.pipeline.prepare` once, :func:`ftastar.pipeline.run` twice, the second reported):
  the improved FT-A*'s planner total (<= 0.25 s), and A*'s search time on the sparse and on the dense
  layout (``world.storage``), each in its own child, in the same run (sparse <= dense).
* ``da1``: A* on MovingAI DA1 (200 scenarios, stride 50) against the C++ yardstick
  (``../shared/tools/astar-ref``) in the same run, through ``benchmarks/bench_astar.py``: three
  alternating pairs, the best of each compared (<= 1.0x).
* ``risk``: ``ft-astar-risk`` on paper-10, warm search time and expansions (<= 3 s) and its optimal
  grid cost against a dense-layout run of the same query (equal to 1e-9).
* ``gen2000``: ``ftastar generate --obstacles 120 --size 2000 2000 150 --size-range 20 60 --seed 1
  --check none``, planned cold: improved FT-A* <= 5 s and <= 1.5 GB, A* <= 4 s and <= 2 GB.
* ``10km``: the same generator, 10 km x 10 km x 200 m at 1 m, 500 obstacles, seed 1: both planners
  within 16 GB (time reported).
* ``seabed``: ``ftastar generate --terrain --cells 4000 4000 --cell-size 2 --seed 1 --scenario ...
  --min-altitude 5 --dz 1`` (8 km x 8 km, 2 x 2 x 1 m voxels), planned corner to corner by A* and the
  improved FT-A*: <= 60 s, <= 8 GB, and every path sample's altitude over the raw netCDF grid
  (bilinear, scipy) >= the minimum altitude.

Memory is in decimal units as the issue states its targets (1 MB = 10^6 B, 1 GB = 10^9 B); the
scaling tables of bench_scale.py use GiB.  A row whose child fails is reported failed with the last
line of its stderr; a child past ``--timeout`` or ``--max-gb`` resident is killed and reported so.
Nothing is hidden: a missed target prints ``FAIL`` with the measured number.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bench_scale import Child, plan_cmd, run_cmd

ROWS = ("paper", "da1", "risk", "gen2000", "10km", "seabed")
GB = 1e9
MB = 1e6

#: A child that prepares a scenario once and plans it ``n`` times in one process; prints one JSON line.
WARM_CHILD = r"""
import json, sys, time
from ftastar.pipeline import prepare, run
from ftastar.world.scenario import load_scenario
scenario, storage, planner, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
sc = load_scenario(scenario)
if storage != "auto":
    sc = sc.model_copy(update={"world": sc.world.model_copy(update={"storage": storage})})
t0 = time.perf_counter()
setup = prepare(sc)
out = {"prepare_s": time.perf_counter() - t0, "queries": []}
for _ in range(n):
    t0 = time.perf_counter()
    result, metrics = run(setup, planner)
    out["queries"].append({"found": result.found, "search_s": result.search_time_s, "total_s": result.total_time_s,
                           "run_s": time.perf_counter() - t0, "expanded": result.expanded_nodes,
                           "length_m": metrics["length_m"], "grid_cost": result.stats.get("grid_cost"),
                           "status": result.status})
print(json.dumps(out))
"""


@dataclass
class Target:
    """One target line: what, the bound, the number measured, and whether it holds."""

    row: str
    metric: str
    bound: float | None  # None: reported, no bound
    unit: str
    measured: float | None = None
    note: str = ""
    higher_ok: bool = False  # True: the measured value must be >= bound

    @property
    def verdict(self) -> str:
        if self.measured is None:
            return "FAIL (not measured)"
        if self.bound is None:
            return "reported"
        ok = self.measured >= self.bound if self.higher_ok else self.measured <= self.bound
        return "pass" if ok else "FAIL"


def _fmt(x: float | None, unit: str) -> str:
    if x is None:
        return "—"
    if unit in ("s", "x"):
        return f"{x:.2f} {unit}" if x < 10 else f"{x:.1f} {unit}"
    if unit in ("MB", "GB"):
        return f"{x:,.0f} {unit}" if unit == "MB" else f"{x:.2f} {unit}"
    if unit == "voxels":
        return f"{x:,.0f}"
    return f"{x:g} {unit}".strip()


def table(targets: Sequence[Target]) -> str:
    """The markdown table: row, metric, target, measured, verdict, note."""
    lines = ["| row | metric | target | measured | verdict | note |", "|---|---|---|---|---|---|"]
    for t in targets:
        bound = "—" if t.bound is None else ("≥ " if t.higher_ok else "≤ ") + _fmt(t.bound, t.unit)
        lines.append(f"| {t.row} | {t.metric} | {bound} | {_fmt(t.measured, t.unit)} | {t.verdict} | {t.note} |")
    return "\n".join(lines)


class Bench:
    """Runs the rows; collects the target lines and the raw results."""

    def __init__(self, args: argparse.Namespace, tmp: Path):
        self.args = args
        self.tmp = tmp
        self.targets: list[Target] = []
        self.raw: dict[str, Any] = {}

    def log(self, msg: str) -> None:
        print(f"  [{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)

    def add(self, *targets: Target) -> None:
        self.targets.extend(targets)
        for t in targets:
            self.log(f"{t.row} {t.metric}: {_fmt(t.measured, t.unit)} ({t.verdict})")

    def child(self, cmd: Sequence[str], timeout_s: float | None = None) -> Child:
        max_gib = self.args.max_gb * GB / 2**30
        return run_cmd(cmd, timeout_s or self.args.timeout, max_gib)

    @staticmethod
    def failure(c: Child) -> str:
        """Why a child did not give a result: killed, or its exit code and stderr's last line."""
        if c.code is None:
            return c.killed
        return f"exit {c.code}: {c.last_err_line()}"

    # -- one cold `ftastar plan` ------------------------------------------------------------
    def cold(self, key: str, scenario: str, planner: str, repeat: int = 1) -> tuple[Child, dict | None]:
        """Best wall of ``repeat`` cold plans; (child, its JSON or None when it failed)."""
        runs = []
        for _ in range(repeat):
            c = self.child(plan_cmd(scenario, planner))
            runs.append(c)
            if c.code not in (0, 3):
                break
        ok = [c for c in runs if c.code in (0, 3)]
        best = min(ok, key=lambda c: c.wall_s) if ok else runs[-1]
        d = json.loads(best.out) if ok else None
        self.raw[key] = {"walls_s": [c.wall_s for c in runs], "rss_gb": [c.rss_gib * 2**30 / GB for c in runs],
                         "json": {k: v for k, v in (d or {}).items() if k not in ("samples", "waypoints",
                                                                                  "samples_heading_deg",
                                                                                  "samples_pitch_deg",
                                                                                  "samples_latlon")},
                         "error": None if ok else self.failure(best)}
        return best, d

    def cold_targets(self, row: str, best: Child, d: dict | None, wall_bound: float | None, rss_bound: float | None,
                     rss_unit: str = "MB", walls: Sequence[float] = ()) -> None:
        scale = MB if rss_unit == "MB" else GB
        if d is None:
            note = self.failure(best)
            self.add(Target(row, "cold process wall", wall_bound, "s", None, note),
                     Target(row, "cold peak RSS", rss_bound, rss_unit, None, note))
            return
        found = "" if d.get("found") else f"no path ({d.get('status')}); "
        note = (f"{found}{d.get('expanded_nodes', 0):,} expanded, {d.get('length_m') or 0:.1f} m, "
                f"search {d.get('search_time_s') or 0:.2f} s, planner total {d.get('total_time_s') or 0:.2f} s")
        if len(walls) > 1:
            note += "; walls " + " / ".join(f"{w:.2f}" for w in walls) + " s"
        rss = best.rss_gib * 2**30 / scale
        self.add(Target(row, "cold process wall", wall_bound, "s", best.wall_s if d.get("found") else None, note),
                 Target(row, "cold peak RSS", rss_bound, rss_unit, rss, ""))

    # -- warm queries in one process -----------------------------------------------------------
    def warm(self, key: str, scenario: str, storage: str, planner: str, n: int = 2) -> dict | None:
        c = self.child([sys.executable, "-c", WARM_CHILD, scenario, storage, planner, str(n)])
        if c.code != 0:
            self.raw[key] = {"error": self.failure(c)}
            return None
        d = json.loads(c.out.strip().splitlines()[-1])
        d["rss_gb"] = c.rss_gib * 2**30 / GB
        self.raw[key] = d
        return d

    # -- rows ------------------------------------------------------------------------------
    def paper(self) -> None:
        rep = self.args.repeat
        best, d = self.cold("paper-10 improved cold", "paper-10", "improved-ft-astar", rep)
        self.cold_targets("paper-10 improved-ft-astar", best, d, 1.5, 400, walls=self.raw["paper-10 improved cold"]
                          ["walls_s"])
        w = self.warm("paper-10 improved warm", "paper-10", "auto", "improved-ft-astar")
        if w is None:
            self.add(Target("paper-10 improved-ft-astar", "warm planner total (2nd query)", 0.25, "s", None,
                            self.raw["paper-10 improved warm"]["error"]))
        else:
            q1, q2 = w["queries"]
            self.add(Target("paper-10 improved-ft-astar", "warm planner total (2nd query)", 0.25, "s", q2["total_s"],
                            f"1st query {q1['total_s']:.2f} s; 2nd: search {q2['search_s']:.3f} s, "
                            f"{q2['expanded']:,} expanded, {q2['length_m']:.1f} m"))
        best, d = self.cold("paper-10 astar cold", "paper-10", "astar", rep)
        self.cold_targets("paper-10 astar", best, d, None, 600, walls=self.raw["paper-10 astar cold"]["walls_s"])
        res = {s: self.warm(f"paper-10 astar warm {s}", "paper-10", s, "astar") for s in ("sparse", "dense")}
        sp, de = res["sparse"], res["dense"]
        if sp is None or de is None:
            bad = [s for s in res if res[s] is None]
            self.add(Target("paper-10 astar", "warm search, sparse", None, "s", None,
                            "; ".join(self.raw[f"paper-10 astar warm {s}"]["error"] for s in bad)))
            return
        ss, ds = sp["queries"][1]["search_s"], de["queries"][1]["search_s"]
        same = abs(sp["queries"][1]["length_m"] - de["queries"][1]["length_m"]) <= 1e-9
        self.add(Target("paper-10 astar", "warm search (2nd query), sparse", ds, "s", ss,
                        f"bound = the dense layout's in the same run; {sp['queries'][1]['expanded']:,} expanded; "
                        f"1st queries sparse {sp['queries'][0]['search_s']:.2f} s / dense "
                        f"{de['queries'][0]['search_s']:.2f} s; same length: {same}"),
                 Target("paper-10 astar", "warm search (2nd query), dense", None, "s", ds,
                        f"child peak RSS sparse {sp['rss_gb'] * 1e3:,.0f} MB / dense {de['rss_gb'] * 1e3:,.0f} MB"))

    def da1(self) -> None:
        import bench_astar

        # the machine's speed drifts by up to 30 % within minutes: alternate 3 pairs, compare the bests
        pairs = [(bench_astar.ours("DA1", 200, 50), bench_astar.yardstick("DA1", 200, 50)) for _ in range(3)]
        ours = min((p[0] for p in pairs), key=lambda r: r["total_search_s"])
        ref = min((p[1] for p in pairs), key=lambda r: r["total_search_s"])
        self.raw["da1"] = {"ours": ours, "cpp": ref, "pairs": pairs}
        ratio = ours["total_search_s"] / ref["total_search_s"]
        walls = " / ".join(f"{o['total_search_s']:.2f}:{c['total_search_s']:.2f}" for o, c in pairs)
        self.add(Target("DA1 A* vs C++ (200, stride 50)", "total search time ratio (bests of 3 pairs)", 1.0, "x",
                        ratio, f"ours {ours['total_search_s']:.2f} s, C++ {ref['total_search_s']:.2f} s (pairs "
                        f"{walls}); mismatches {max(p[0].get('mismatches', 0) for p in pairs)} / "
                        f"{max(p[1]['mismatches'] for p in pairs)}"))

    def risk(self) -> None:
        w = self.warm("paper-10 risk warm sparse", "paper-10", "auto", "ft-astar-risk")
        if w is None:
            self.add(Target("paper-10 ft-astar-risk", "warm search (2nd query)", 3.0, "s", None,
                            self.raw["paper-10 risk warm sparse"]["error"]))
            return
        q1, q2 = w["queries"]
        dense = self.warm("paper-10 risk dense", "paper-10", "dense", "ft-astar-risk", n=1)
        if dense is None:
            cost_note = "dense reference failed: " + self.raw["paper-10 risk dense"]["error"]
        else:
            dc = dense["queries"][0]["grid_cost"]
            cost_note = (f"grid cost {q2['grid_cost']:.9g}, dense layout {dc:.9g} "
                         f"(|diff| {abs(q2['grid_cost'] - dc):.1e}); dense search {dense['queries'][0]['search_s']:.1f} s")
        self.add(Target("paper-10 ft-astar-risk", "warm search (2nd query)", 3.0, "s", q2["search_s"],
                        f"1st query {q1['search_s']:.1f} s; {cost_note}"),
                 Target("paper-10 ft-astar-risk", "expanded (2nd query)", None, "voxels", q2["expanded"], ""))

    def generated(self, row: str, params: list[str], bounds: dict[str, tuple[float | None, float]]) -> None:
        world = self.tmp / f"{row.replace(' ', '_')}.yaml"
        g = self.child([sys.executable, "-m", "ftastar.cli.main", "generate", *params, "--out", str(world), "--quiet"])
        self.log(f"{row}: generate {g.wall_s:.1f} s")
        if g.code != 0:
            for planner in bounds:
                self.add(Target(f"{row} {planner}", "cold process wall", bounds[planner][0], "s", None,
                                "generate: " + self.failure(g)))
            return
        for planner, (wall_b, rss_b) in bounds.items():
            best, d = self.cold(f"{row} {planner}", str(world), planner)
            self.cold_targets(f"{row} {planner}", best, d, wall_b, rss_b, "GB")

    def gen2000(self) -> None:
        self.generated("generated 2000x2000x150 m", ["--obstacles", "120", "--size", "2000", "2000", "150",
                                                      "--size-range", "20", "60", "--seed", "1", "--check", "none"],
                       {"improved-ft-astar": (5.0, 1.5), "astar": (4.0, 2.0)})

    def km10(self) -> None:
        self.generated("10 km x 10 km x 200 m", ["--obstacles", "500", "--size", "10000", "10000", "200",
                                                  "--size-range", "20", "60", "--seed", "1", "--check", "none"],
                       {"improved-ft-astar": (None, 16.0), "astar": (None, 16.0)})

    def seabed(self) -> None:
        nc, yml = self.tmp / "seabed.nc", self.tmp / "seabed.yaml"
        g = self.child([sys.executable, "-m", "ftastar.cli.main", "generate", "--terrain", "--out", str(nc),
                        "--cells", "4000", "4000", "--cell-size", "2", "--seed", "1", "--scenario", str(yml),
                        "--min-altitude", "5", "--dz", "1", "--quiet"])
        self.log(f"seabed: generate {g.wall_s:.1f} s")
        row = "seabed 4000x4000 at 2 m"
        if g.code != 0:
            self.add(Target(row, "cold process wall", 60.0, "s", None, "generate: " + self.failure(g)))
            return
        min_alt = float(yaml.safe_load(yml.read_text(encoding="utf-8"))["world"]["terrain"]["min_altitude_m"])
        raw = raw_seabed(nc)
        for planner in ("astar", "improved-ft-astar"):
            best, d = self.cold(f"{row} {planner}", str(yml), planner)
            self.cold_targets(f"{row} {planner}", best, d, 60.0, 8.0, "GB")
            if d is None or not d.get("found"):
                continue
            S = np.asarray(d["samples"], dtype=np.float64)
            alt = S[:, 2] - raw(S[:, :2])
            outside = int(np.isnan(alt).sum())
            span = float(np.hypot(*(S[-1, :2] - S[0, :2])))
            self.add(Target(f"{row} {planner}", "min sample altitude over the raw grid", min_alt, "m",
                            float(np.nanmin(alt)) if outside < len(alt) else None,
                            f"{len(S):,} samples, {outside} outside the grid; start-goal {span:,.0f} m",
                            higher_ok=True))

    def run(self, rows: Sequence[str]) -> None:
        steps: dict[str, Callable[[], None]] = {"paper": self.paper, "da1": self.da1, "risk": self.risk,
                                                "gen2000": self.gen2000, "10km": self.km10, "seabed": self.seabed}
        for r in rows:
            self.log(f"row {r}")
            steps[r]()


def raw_seabed(nc: Path) -> Callable[[np.ndarray], np.ndarray]:
    """Bilinear elevation of the raw netCDF grid at (x, y) points, m (NaN outside)."""
    import xarray as xr
    from scipy.interpolate import RegularGridInterpolator

    with xr.open_dataset(nc) as ds:
        f = RegularGridInterpolator((ds["y"].values, ds["x"].values), ds["elevation"].values.astype(np.float64),
                                    bounds_error=False, fill_value=np.nan)
    return lambda P: f(np.c_[P[:, 1], P[:, 0]])


def warm_up(timeout_s: float, tmp: Path) -> None:
    """Fill numba's on-disk cache (a tiny world, every planner the rows use) so no row pays compilation."""
    world = tmp / "warm.yaml"
    run_cmd([sys.executable, "-m", "ftastar.cli.main", "generate", "--obstacles", "2", "--size", "60", "60", "30",
             "--seed", "1", "--check", "none", "--out", str(world), "--quiet"], timeout_s)
    for planner in ("astar", "improved-ft-astar", "ft-astar-risk"):
        run_cmd(plan_cmd(world, planner), timeout_s)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--rows", default=",".join(ROWS),
                    help=f"comma-separated rows to run, of {', '.join(ROWS)} (default all)")
    ap.add_argument("--repeat", type=int, default=2, help="cold paper-10 runs per planner, best wall kept (default 2)")
    ap.add_argument("--timeout", type=float, default=600.0, help="kill a child after this, s (default 600)")
    ap.add_argument("--max-gb", type=float, default=20.0, help="kill a child past this resident memory, GB (default 20)")
    ap.add_argument("--json", type=Path, default=None, help="write the target lines and raw results here")
    args = ap.parse_args(argv)
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad:
        ap.error(f"--rows: unknown {', '.join(bad)}; choose from {', '.join(ROWS)}")
    t0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    with tempfile.TemporaryDirectory(prefix="ftastar-store-") as td:
        bench = Bench(args, Path(td))
        warm_up(args.timeout, Path(td))
        bench.run(rows)
    print(f"Issue #13 targets, {t0} to {time.strftime('%H:%M UTC', time.gmtime())}, rows {', '.join(rows)}\n")
    print(table(bench.targets))
    if args.json:
        args.json.write_text(json.dumps({"targets": [t.__dict__ | {"verdict": t.verdict} for t in bench.targets],
                                         "raw": bench.raw}, indent=1, default=str), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
