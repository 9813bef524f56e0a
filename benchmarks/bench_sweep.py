"""Sweep machinery: speed-up with worker processes and overhead against calling the planners directly.

The same 200-run sweep (50 generated 80 x 80 x 40 m worlds x astar, ft-astar,
ft-astar-risk, improved-ft-astar) is run

* directly: one warm process, ``generate`` + ``run`` in a loop (the reference),
* with ``ftastar sweep`` on a local cluster of 1 and of 2 worker processes
  (default per-scenario tasks), and with 2 workers and per-run tasks.

Reported per configuration (best of ``--repeat``): wall time of the compute
phase (cluster start-up and warm-up separately), speed-up over 1 worker (goal
>= 1.7x with 2 workers on 2 cores), and the overhead of the machinery against
the direct loop (goal <= 5 %) twice: in wall time, and in CPU time summed over
every process of the sweep (client + scheduler, nannies, workers, planning
children; sampled with psutil) -- CPU time is what contention from other
processes on a shared machine distorts least.  The load average is printed
with every row; ``--quiet-load`` waits (up to 10 min) for a quiet machine first.

Run: ``.venv/bin/python benchmarks/bench_sweep.py [--worlds 50] [--repeat 2] [--skip-per-run]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sqlite3
import tempfile
import threading
import time
from pathlib import Path

import psutil
import yaml

PLANNERS = ["astar", "ft-astar", "ft-astar-risk", "improved-ft-astar"]


def spec_dict(worlds: int, tasks: str = "per-scenario") -> dict:
    half = worlds // 2
    return {"name": "bench", "scenarios": [{"generate": {"obstacles": [4, 10], "count": half, "seed0": 100,
                                                         "size": [80, 80, 40]}}],
            "planners": PLANNERS, "timeout_s": 300, "tasks": tasks}


class CpuMeter:
    """CPU seconds (user + system) of this process and all its descendants, sampled every 0.5 s."""

    def __init__(self):
        self.seen: dict[tuple[int, float], float] = {}
        self.me = psutil.Process()
        self._stop = threading.Event()
        self.t = threading.Thread(target=self._loop, daemon=True)
        self.t.start()

    def _sample(self):
        for p in [self.me, *self.me.children(recursive=True)]:
            try:
                c = p.cpu_times()
                self.seen[(p.pid, p.create_time())] = c.user + c.system
            except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
                pass

    def _loop(self):
        while not self._stop.is_set():
            self._sample()
            time.sleep(0.5)

    def total(self) -> float:
        self._sample()
        return sum(self.seen.values())

    def stop(self):
        self._stop.set()
        self.t.join()


def _direct_in_process(spec_path: str) -> dict:
    from ftastar.experiments.generator import generate, params_from_dict
    from ftastar.experiments.sweep import expand_runs, expand_sources, load_spec
    from ftastar.pipeline import run

    spec, _, base = load_spec(spec_path)
    sources = expand_sources(spec, base)
    runs = expand_runs(spec)
    g = generate(params_from_dict(sources[0].generator | {"obstacles": 3}), 999)  # warm-up: JIT cache loads
    for r in runs:
        run(g.setup, r.planner, r.params)
    t0, c0 = time.perf_counter(), time.process_time()
    n = 0
    for src in sources:
        g = generate(params_from_dict(src.generator), src.seed)
        for r in runs:
            s2 = dataclasses.replace(g.setup, problem=dataclasses.replace(g.setup.problem, seed=r.seed))
            run(s2, r.planner, r.params)
            n += 1
    return {"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0, "runs": n}


def direct(spec_path: Path) -> tuple[float, float, int]:
    """The reference: the same runs in one fresh warm process, no machinery (world built once per scenario).

    A fresh process each time, so it runs the same code as the sweep's planning children even
    while the source tree is being edited.
    """
    import json
    import subprocess
    import sys

    code = (f"import json, sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_sweep as b; "
            f"print(json.dumps(b._direct_in_process({str(spec_path)!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    r = json.loads(out.strip().splitlines()[-1])
    return r["wall"], r["cpu"], r["runs"]


def swept(spec_path: Path, workers: int, db: Path) -> dict:
    from ftastar.experiments.sweep import run_sweep

    for f in db.parent.glob(db.name + "*"):
        f.unlink()
    meter = CpuMeter()
    marks = {}
    o = run_sweep(spec_path, db=db, workers=workers, progress=False, log=lambda s: None,
                  on_phase=lambda ph: marks.__setitem__(ph, meter.total()))
    cpu_all = meter.total()
    meter.stop()
    con = sqlite3.connect(db)
    inside = con.execute("SELECT SUM(run_wall_s) FROM runs").fetchone()[0] or 0.0
    inside += con.execute("SELECT SUM(w) FROM (SELECT MAX(world_time_s) w FROM runs GROUP BY scenario_hash)").fetchone()[0] or 0.0
    con.close()
    return {"o": o, "cpu_compute": marks["done"] - marks["compute"], "cpu_all": cpu_all, "inside": inside}


def wait_quiet(limit: float, max_wait_s: float = 600) -> None:
    t0 = time.monotonic()
    while os.getloadavg()[0] > limit and time.monotonic() - t0 < max_wait_s:
        time.sleep(10)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-per-run", action="store_true")
    ap.add_argument("--quiet-load", type=float, default=None, help="wait until the 1-min load average is below this")
    ap.add_argument("--pairs", type=int, default=0,
                    help="only the overhead: N alternations of (direct loop, 1-worker sweep), paired comparison")
    args = ap.parse_args()
    if args.pairs:
        return overhead_pairs(args)
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    sp = tmp / "spec.yaml"
    sp.write_text(yaml.safe_dump(spec_dict(args.worlds)))
    sp_run = tmp / "spec_run.yaml"
    sp_run.write_text(yaml.safe_dump(spec_dict(args.worlds, "per-run")))
    configs = [("sweep, 1 worker", sp, 1), ("sweep, 2 workers", sp, 2)]
    if not args.skip_per_run:
        configs.append(("sweep, 2 workers, per-run tasks", sp_run, 2))

    def load():
        return "/".join(f"{x:.1f}" for x in os.getloadavg())

    best: dict[str, dict] = {}
    for rep in range(args.repeat):
        if args.quiet_load is not None:
            wait_quiet(args.quiet_load)
        wall, cpu, n = direct(sp)
        r = {"wall": wall, "cpu": cpu, "start": 0.0, "runs": n, "load": load(), "inside": None, "workers": 1}
        if "direct" not in best or wall < best["direct"]["wall"]:
            best["direct"] = r
        for name, spec, w in configs:
            x = swept(spec, w, tmp / f"{w}-{spec.stem}.sqlite")
            o = x["o"]
            r = {"wall": o.compute_s, "cpu": x["cpu_compute"], "start": o.startup_s, "runs": o.new, "load": load(),
                 "inside": x["inside"], "workers": w, "total_wall": o.elapsed_s}
            if name not in best or r["wall"] < best[name]["wall"]:
                best[name] = r
        print(f"repetition {rep + 1}/{args.repeat} done (load {load()})", flush=True)

    d = best["direct"]
    one = best["sweep, 1 worker"]
    two = best["sweep, 2 workers"]
    print(f"\n{d['runs']} runs = {args.worlds} worlds x {len(PLANNERS)} planners; {os.cpu_count()} cores; best of "
          f"{args.repeat}")
    hdr = (f"{'configuration':33s} {'runs':>4s} {'start s':>7s} {'compute s':>9s} {'runs/s':>6s} {'speed-up':>8s} "
           f"{'wall vs direct':>14s} {'CPU s':>6s} {'CPU vs direct':>13s} {'idle+dispatch':>13s} {'load 1/5/15':>12s}")
    print(hdr)
    print("-" * len(hdr))
    for name in ["direct", *[c[0] for c in configs]]:
        r = best[name]
        label = "direct loop (1 process)" if name == "direct" else name
        sp_up = f"{one['wall'] / r['wall']:.2f}x" if name != "direct" else "-"
        wv = f"{100 * (r['wall'] - d['wall']) / d['wall']:+.1f}%"
        cv = f"{100 * (r['cpu'] - d['cpu']) / d['cpu']:+.1f}%"
        idle = f"{100 * (1 - r['inside'] / (r['workers'] * r['wall'])):.1f}%" if r["inside"] else "-"
        print(f"{label:33s} {r['runs']:4d} {r['start']:7.1f} {r['wall']:9.1f} {r['runs'] / r['wall']:6.2f} {sp_up:>8s} "
              f"{wv:>14s} {r['cpu']:6.1f} {cv:>13s} {idle:>13s} {r['load']:>12s}")
    n = d["runs"]
    print(f"\nspeed-up, 2 workers over 1 (compute phase): {one['wall'] / two['wall']:.2f}x (goal >= 1.7x); "
          f"with start-up: {(one['wall'] + one['start']) / (two['wall'] + two['start']):.2f}x")
    print(f"machinery overhead, 1 worker vs the direct loop: wall {100 * (one['wall'] - d['wall']) / d['wall']:+.1f}% "
          f"({1000 * (one['wall'] - d['wall']) / n:+.1f} ms a run), CPU {100 * (one['cpu'] - d['cpu']) / d['cpu']:+.1f}% "
          f"({1000 * (one['cpu'] - d['cpu']) / n:+.1f} ms a run); goal <= 5 %")
    print(f"cluster start-up + warm-up (once per sweep): {one['start']:.1f} s with 1 worker, {two['start']:.1f} s with 2")
    print(f"(databases in {tmp})")


def overhead_pairs(args) -> None:
    """Alternate the direct loop and a 1-worker sweep to compare them under the same machine load."""
    import statistics

    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    sp = tmp / "spec.yaml"
    sp.write_text(yaml.safe_dump(spec_dict(args.worlds)))
    d_w, s_w, d_c, s_c, inside = [], [], [], [], []
    for i in range(args.pairs):
        if args.quiet_load is not None:
            wait_quiet(args.quiet_load)
        w, c, n = direct(sp)
        x = swept(sp, 1, tmp / "pair.sqlite")
        d_w.append(w)
        d_c.append(c)
        s_w.append(x["o"].compute_s)
        s_c.append(x["cpu_compute"])
        inside.append(x["inside"])
        print(f"pair {i + 1}: direct {w:.2f} s wall / {c:.2f} s CPU; sweep {s_w[-1]:.2f} s wall / {s_c[-1]:.2f} s CPU "
              f"(all processes), planning code {inside[-1]:.2f} s; load {os.getloadavg()[0]:.1f}", flush=True)
    rel = [100 * (b - a) / a for a, b in zip(d_w, s_w)]
    relc = [100 * (b - a) / a for a, b in zip(d_c, s_c)]
    gap = [1000 * (b - i) / n for b, i in zip(s_w, inside)]
    print(f"\n{n} runs; {args.pairs} pairs")
    print(f"wall: direct min {min(d_w):.2f} s, sweep min {min(s_w):.2f} s -> {100 * (min(s_w) - min(d_w)) / min(d_w):+.1f}% "
          f"(paired median {statistics.median(rel):+.1f}%, range {min(rel):+.1f}..{max(rel):+.1f}%)")
    print(f"CPU (sweep: all processes): paired median {statistics.median(relc):+.1f}% "
          f"(range {min(relc):+.1f}..{max(relc):+.1f}%)")
    print(f"worker time outside planning code: median {statistics.median(gap):.1f} ms a run "
          f"({100 * statistics.median([(b - i) / b for b, i in zip(s_w, inside)]):.1f}% of the compute phase)")


if __name__ == "__main__":
    main()
