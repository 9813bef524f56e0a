"""Scaling of a world layout: process wall time and peak RSS of ``ftastar plan`` against volume and path length.

Run: ``.venv/bin/python benchmarks/bench_scale.py [--storage sparse|dense] [--quick] [--plot docs/img/scaling-sparse.png]``

Issue #13: ``--storage dense`` (the padded arrays over the whole volume) is the
baseline recorded in docs/benchmarks.md; ``--storage sparse`` (the default, the
block store) must beat it.  The layout is the scenario key ``world: {storage: ...}``
written into every generated world.  ``--baseline docs/benchmarks.md`` draws the
recorded dense rows (the table of its "Scaling of the dense world" section) beside
the measured ones in the plot.  The issue's target rows are ``benchmarks/bench_store.py``.

Seeded worlds
are drawn with :func:`ftastar.experiments.generator.generate` (``check="none"``)
at a fixed obstacle density (obstacles per 10^6 m^3), 1 m voxels, a fixed height
and a square footprint that grows so the volume steps by about x3 from 10^7
voxels upward.  For each world, ``ftastar plan WORLD --planner P --json`` runs in
a child process per planner (A* and improved FT-A*); the table gives the child's
wall time and peak RSS (``os.wait4`` resource usage of that one child), the
expanded nodes and the path length from its JSON.

Dense layout: a world the program itself refuses (its estimate, :func:`ftastar.world.grid.estimate_memory_bytes`,
over 80 % of the available memory: exit 2 before allocating) is recorded as
``refused (estimate X)``; a world under that limit but with an estimate over
``--max-gib`` is not run (``skipped``), to leave room for the rest of the machine.  Either layout: a child
whose resident memory passes ``--max-gib`` is killed (``killed``, with the size it had reached); a run that would pass the time
budget (projected from the last run of the same planner, linear in the volume)
is skipped and says so.  A second series keeps one world and moves the goal
along x so the start-goal distance grows.

A warm-up plan on a tiny world runs first (not recorded) so numba's on-disk
cache is filled and no row pays the compilation.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ftastar.experiments.generator import generate, scenario_yaml
from ftastar.world.grid import VoxelGrid, available_memory_bytes, estimate_memory_bytes

PLANNERS = ("astar", "improved-ft-astar")
STORAGES = ("sparse", "dense")
HEIGHT_M = 100.0
DENSITY_PER_1E6 = 0.2  # obstacles per 10^6 m^3 (the #13 2000 x 2000 x 150 m world has 120 in 6e8 m^3)
SIZE_RANGE_M = (20.0, 60.0)
VOLUMES = (1e7, 3e7, 1e8, 3e8, 6e8, 1e9, 3e9, 1e10)
QUICK_VOLUMES = (1e7, 3e7, 1e8)
PATH_WORLD = 1e8  # voxels of the path-length world
PATH_DISTANCES_M = (100.0, 200.0, 400.0, 800.0)
QUICK_PATH_DISTANCES_M = (100.0, 200.0)
QUICK_PATH_WORLD = 1e7
KIB_PER_GIB = 2**20


@dataclass
class Row:
    """One child run: what was planned and what it cost."""

    series: str
    label: str
    voxels: float
    planner: str
    status: str = "ok"
    wall_s: float | None = None
    rss_gib: float | None = None
    expanded: int | None = None
    length_m: float | None = None
    straight_m: float | None = None
    note: str = ""
    extra: dict = field(default_factory=dict)
    storage: str = "dense"  # rows written before the storage column were all dense


@dataclass
class Child:
    """What one child process did: exit code (None: killed), wall s, peak RSS GiB, its output, why it was killed."""

    code: int | None
    wall_s: float
    rss_gib: float
    out: str
    err: str
    killed: str = ""

    def last_err_line(self, width: int = 160) -> str:
        """The last non-empty line of its stderr (what a failed row prints)."""
        lines = [ln for ln in self.err.strip().splitlines() if ln.strip()]
        return (lines[-1] if lines else "")[:width]


def world_size(voxels: float) -> tuple[float, float, float]:
    """Square footprint at ``HEIGHT_M`` holding about ``voxels`` 1 m voxels, metres."""
    side = round((voxels / HEIGHT_M) ** 0.5)
    return (float(side), float(side), HEIGHT_M)


def with_storage(d: dict, storage: str | None) -> dict:
    """A scenario dict whose ``world.storage`` is ``storage`` (None: leave it to ``auto``)."""
    if storage is None:
        return d
    return dict(d, world=dict(d["world"], storage=storage))


def make_world(voxels: float, seed: int, out: Path, storage: str | None = None) -> tuple[Path, dict]:
    """Write a seeded generated scenario of about ``voxels`` voxels; returns its path and its YAML dict."""
    size = world_size(voxels)
    n = max(1, round(DENSITY_PER_1E6 * size[0] * size[1] * size[2] / 1e6))
    params = {"obstacles": n, "size": list(size), "resolution": 1.0, "size_range": list(SIZE_RANGE_M),
              "check": "none", "name": f"scale-{int(size[0])}x{int(size[1])}x{int(size[2])}"}
    sc = generate(params, seed).scenario
    d = with_storage(yaml.safe_load(scenario_yaml(sc)), storage)
    out.write_text(yaml.safe_dump(d, sort_keys=False, width=100), encoding="utf-8")
    return out, d


def estimate_gib(size: tuple[float, float, float]) -> float:
    """The program's own memory estimate of the dense layout (world + safety field) for a 1 m grid of ``size``, GiB."""
    grid = VoxelGrid.from_size(size, (1.0, 1.0, 1.0), field="size")
    return estimate_memory_bytes(grid, True) / 2**30


def _rss_kib(pid: int) -> int:
    """Resident set of a live process, KiB (0 when it is gone)."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def run_cmd(cmd: Sequence[str], timeout_s: float, max_rss_gib: float | None = None) -> Child:
    """Run ``cmd`` in a child; kill it past ``timeout_s`` or when its resident memory passes ``max_rss_gib``.

    Peak RSS is the child's own ``ru_maxrss`` from ``os.wait4`` (that one process).
    """
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(list(cmd), stdout=out, stderr=err)
        deadline = t0 + timeout_s
        killed = ""
        while True:
            pid, status, rusage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            rss = _rss_kib(proc.pid) / KIB_PER_GIB
            if time.perf_counter() > deadline:
                killed = f"killed after {timeout_s:.0f} s"
            elif max_rss_gib is not None and rss > max_rss_gib:
                killed = f"killed at {rss:.1f} GiB resident (cap {max_rss_gib:g} GiB)"
            if killed:
                proc.kill()
                _, status, rusage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.05)
        wall = time.perf_counter() - t0
        proc.returncode = -1  # reaped by wait4; keep Popen from waiting again
        out.seek(0)
        err.seek(0)
        code = None if killed else os.waitstatus_to_exitcode(status)
        return Child(code, wall, rusage.ru_maxrss / KIB_PER_GIB,  # ru_maxrss is KiB on Linux
                     out.read().decode("utf-8", "replace"), err.read().decode("utf-8", "replace"), killed)


def plan_cmd(world: Path | str, planner: str) -> list[str]:
    """``ftastar plan WORLD --planner P --json --quiet`` through this interpreter."""
    return [sys.executable, "-m", "ftastar.cli.main", "plan", str(world), "--planner", planner, "--json", "--quiet"]


def run_child(world: Path, planner: str, timeout_s: float, max_rss_gib: float | None = None) -> Child:
    """``ftastar plan WORLD --planner P --json`` in a child."""
    return run_cmd(plan_cmd(world, planner), timeout_s, max_rss_gib)


def _straight(d: dict) -> float:
    s, g = d["start"], d["goal"]
    return sum((a - b) ** 2 for a, b in zip(s, g)) ** 0.5


def measure(row: Row, world: Path, timeout_s: float, repeat: int = 1, max_rss_gib: float | None = None) -> Row:
    """Run one child (best wall of ``repeat``) and fill ``row`` from its exit code, resources and JSON."""
    runs = [run_child(world, row.planner, timeout_s, max_rss_gib)]
    while len(runs) < repeat and runs[-1].code == 0:
        runs.append(run_child(world, row.planner, timeout_s, max_rss_gib))
    c = min(runs, key=lambda r: r.wall_s) if runs[-1].code == 0 else runs[-1]
    if len(runs) > 1:
        row.note = (row.note + "; " if row.note else "") + "walls " + " / ".join(f"{r.wall_s:.1f}" for r in runs) + " s"
    row.wall_s, row.rss_gib = c.wall_s, c.rss_gib
    if c.code is None:
        row.status, row.note = ("timeout" if c.killed.startswith("killed after") else "killed"), c.killed
    elif c.code == 2:
        m = re.search(r"needs about ([0-9.]+ ?[KMGT]i?B)", c.err)
        row.status = f"refused (estimate {m.group(1)})" if m else "refused"
        row.note = "" if m else c.last_err_line()
    elif c.code != 0 and c.code != 3:
        row.status, row.note = f"exit {c.code}", c.last_err_line()
    else:
        d = json.loads(c.out)
        row.status = "ok" if d.get("found") else f"no path ({d.get('status')})"
        row.expanded = d.get("expanded_nodes")
        row.length_m = d.get("length_m")
        stats = d.get("stats") or {}
        wt = d.get("world_timings_s") or {}
        row.extra = {"search_s": d.get("search_time_s"), "total_s": d.get("total_time_s"),
                     "world_s": wt.get("world_total_s"), "stored_bytes": wt.get("stored_bytes"),
                     "search_blocks": stats.get("search_blocks"), "search_state_bytes": stats.get("search_state_bytes"),
                     "prune_s": stats.get("prune_s"), "field_fill_s": stats.get("field_fill_s")}
    return row


class Budget:
    """Time budget: skip a run whose projection (last wall of the planner x volume ratio) passes it."""

    def __init__(self, seconds: float) -> None:
        self.end = time.perf_counter() + seconds
        self.last: dict[str, tuple[float, float]] = {}

    def projection(self, planner: str, voxels: float) -> float | None:
        if planner not in self.last:
            return None
        wall, vox = self.last[planner]
        return wall * max(1.0, voxels / vox)

    def left(self) -> float:
        return self.end - time.perf_counter()


def volume_series(volumes: Sequence[float], args: argparse.Namespace, tmp: Path, budget: Budget) -> list[Row]:
    rows: list[Row] = []
    dense = args.storage == "dense"
    for v in volumes:
        size = world_size(v)
        vox = size[0] * size[1] * size[2]
        label = f"{int(size[0])}x{int(size[1])}x{int(size[2])}"
        est = estimate_gib(size)
        path = None
        for planner in PLANNERS:
            row = Row("volume", label, vox, planner, storage=args.storage)
            proj = budget.projection(planner, vox)
            # the program's own limit on a dense world: it exits 2 at once
            refuses = dense and est * 2**30 > 0.8 * available_memory_bytes()
            if dense and est > args.max_gib and not refuses:
                row.status, row.note = "skipped", f"estimate {est:.1f} GiB > --max-gib {args.max_gib:g}"
            elif proj is not None and proj * args.repeat > budget.left() and not refuses:
                row.status, row.note = "skipped", f"projected {proj:.0f} s > budget left {max(0, budget.left()):.0f} s"
            else:
                if path is None:
                    path, d = make_world(v, args.seed, tmp / f"vol-{label}.yaml", args.storage)
                    n_obs = len(d["world"]["obstacles"])
                row.straight_m = _straight(d)
                row.note = f"{n_obs} obstacles" + (f", estimate {est:.1f} GiB" if dense else "")
                measure(row, path, args.timeout, args.repeat, args.max_gib)
                if row.wall_s is not None and row.status == "ok":
                    budget.last[planner] = (row.wall_s, vox)
            rows.append(row)
            print(f"  {row.series} {args.storage} {label} {planner}: {row.status} {row.wall_s or 0:.1f} s "
                  f"{row.rss_gib or 0:.2f} GiB", file=sys.stderr, flush=True)
    return rows


def path_series(world_voxels: float, distances: Sequence[float], args: argparse.Namespace, tmp: Path,
                budget: Budget) -> list[Row]:
    rows: list[Row] = []
    size = world_size(world_voxels)
    _, d = make_world(world_voxels, args.seed + 1, tmp / "path-base.yaml", args.storage)
    label0 = f"{int(size[0])}x{int(size[1])}x{int(size[2])}"
    start = d["start"]
    for dist in distances:
        goal = [min(start[0] + dist, size[0] - 20.0), start[1], start[2]]
        d2 = dict(d, goal=goal, name=f"{d['name']}-d{int(dist)}")
        p = tmp / f"path-{int(dist)}.yaml"
        p.write_text(yaml.safe_dump(d2, sort_keys=False), encoding="utf-8")
        for planner in PLANNERS:
            row = Row("path", label0, size[0] * size[1] * size[2], planner, straight_m=_straight(d2),
                      storage=args.storage)
            if budget.left() < 0:
                row.status, row.note = "skipped", "time budget spent"
            else:
                measure(row, p, args.timeout, args.repeat, args.max_gib)
            rows.append(row)
            print(f"  path {args.storage} {dist:.0f} m {planner}: {row.status} {row.wall_s or 0:.1f} s",
                  file=sys.stderr, flush=True)
    return rows


def _f(x: Any, fmt: str) -> str:
    return "—" if x is None else format(x, fmt)


def table(rows: list[Row], by_path: bool) -> str:
    """Markdown table of the rows; "world" and "planner" are the child's own build and planner-total times."""
    common = ("| storage | planner | status | wall (s) | world (s) | planner (s) | peak RSS (GiB) | stored (MB) "
              "| expanded | path (m) | note |")
    head = ("| start–goal (m) " if by_path else "| world (m, 1 m voxels) | voxels ") + common
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        ok = r.status == "ok"
        stored = r.extra.get("stored_bytes")
        cells = [_f(r.wall_s, ".1f") if ok else "—", _f(r.extra.get("world_s"), ".1f") if ok else "—",
                 _f(r.extra.get("total_s"), ".1f") if ok else "—", _f(r.rss_gib, ".2f") if ok else "—",
                 _f(None if stored is None else stored / 1e6, ",.0f"),
                 _f(r.expanded, ",d"), _f(r.length_m, ".0f"), r.note]
        first = [_f(r.straight_m, ".0f")] if by_path else [r.label, f"{r.voxels:.1e}"]
        lines.append("| " + " | ".join([*first, r.storage, r.planner, r.status, *cells]) + " |")
    return "\n".join(lines)


def _num(cell: str) -> float | None:
    cell = cell.strip().replace(",", "")
    try:
        return float(cell)
    except ValueError:
        return None


def baseline_rows(doc: Path) -> list[Row]:
    """The dense rows recorded in ``doc``'s "Scaling of the dense world" section (its two markdown tables).

    The first table is the volume series (world, voxels, planner, status, wall, RSS, expanded, path, note),
    the second the path-length series (start-goal, planner, status, wall, RSS, expanded, path, note).
    """
    text = doc.read_text(encoding="utf-8")
    m = re.search(r"^## Scaling of the dense world.*?(?=^## |\Z)", text, flags=re.S | re.M)
    if not m:
        raise SystemExit(f"{doc}: no '## Scaling of the dense world' section")
    tables: list[list[list[str]]] = []
    prev = False
    for line in m.group(0).splitlines():
        is_row = line.startswith("|") and not line.startswith("|---")
        if is_row and not prev:
            tables.append([])
        if line.startswith("|"):
            prev = True
            if is_row:
                tables[-1].append([c.strip() for c in line.strip().strip("|").split("|")])
        else:
            prev = False
    rows: list[Row] = []
    for series, tab in zip(("volume", "path"), tables):
        for cells in tab[1:]:  # tab[0] is the header
            if series == "volume":
                label, vox, planner, status, wall, rss, exp, length, note = cells[:9]
                r = Row("volume", label, float(vox), planner, status, storage="dense", note=note)
            else:
                dist, planner, status, wall, rss, exp, length, note = cells[:8]
                r = Row("path", "", 0.0, planner, status, straight_m=_num(dist), storage="dense", note=note)
            r.wall_s, r.rss_gib, r.length_m = _num(wall), _num(rss), _num(length)
            e = _num(exp)
            r.expanded = None if e is None else int(e)
            rows.append(r)
    return rows


def plot(vol: list[Row], path: list[Row], out: Path, baseline: Sequence[Row] = ()) -> None:
    """Time and RSS against volume, time against path length; the baseline's rows drawn faded beside."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    marks = {"astar": ("o", "A*"), "improved-ft-astar": ("s", "improved FT-A*")}
    colours = {"astar": "C0", "improved-ft-astar": "C1"}
    storages = sorted({r.storage for r in vol + path})
    series = [(vol, path, "-", 1.0, "")]
    if baseline:
        series.append(([r for r in baseline if r.series == "volume"], [r for r in baseline if r.series == "path"],
                       ":", 0.45, " (dense, recorded)"))
    for v_rows, p_rows, ls, alpha, suffix in series:
        for planner, (m, name) in marks.items():
            lab = name + (suffix or (f" ({storages[0]})" if len(storages) == 1 else ""))
            kw = dict(color=colours[planner], alpha=alpha, ls=ls, marker=m, label=lab)
            ok = [r for r in v_rows if r.planner == planner and r.status == "ok"]
            axes[0].loglog([r.voxels for r in ok], [r.wall_s for r in ok], **kw)
            axes[1].loglog([r.voxels for r in ok], [r.rss_gib for r in ok], **kw)
            okp = sorted((r for r in p_rows if r.planner == planner and r.status == "ok"),
                         key=lambda r: r.straight_m or 0.0)
            axes[2].plot([r.straight_m for r in okp], [r.wall_s for r in okp], **kw)
            if not suffix:
                for r in okp:  # the expanded nodes explain the outliers
                    axes[2].annotate(f"{r.expanded:,} exp.", (r.straight_m, r.wall_s), textcoords="offset points",
                                     xytext=(4, 6 if planner == "improved-ft-astar" else -12), fontsize=7)
    ok_all = [r for r in vol if r.status == "ok"]
    if ok_all:  # a slope-1 guide: cost proportional to the volume
        lo, hi = min(r.voxels for r in ok_all), max(r.voxels for r in ok_all)
        for ax, key in ((axes[0], "wall_s"), (axes[1], "rss_gib")):
            y = min(getattr(r, key) for r in ok_all if r.voxels == lo)
            ax.loglog([lo, hi], [y, y * hi / lo], "--", color="grey", lw=1, label="∝ volume")
    builds = [r for r in vol if r.planner == "astar" and r.status == "ok" and r.extra.get("world_s") is not None]
    if builds:  # the world build alone (from the A* runs): follows the obstacle surfaces
        axes[0].loglog([r.voxels for r in builds], [r.extra["world_s"] for r in builds], "-", color="C2", lw=1,
                       marker=".", label="world build (in the A* runs)")
    for r in vol:  # a row that did not finish: a mark at the top of both volume panels, in the planner's colour
        if r.status == "ok":
            continue
        for ax in axes[:2]:
            ax.axvline(r.voxels, color=colours.get(r.planner, "grey"), ls=":", lw=1)
            ax.annotate(f"{marks.get(r.planner, ('', r.planner))[1]}: {r.status.split(' (')[0]}", (r.voxels, 0.97),
                        rotation=90, fontsize=7, color=colours.get(r.planner, "grey"),
                        xycoords=("data", "axes fraction"), ha="right", va="top")
    axes[0].set(xlabel="world volume (voxels, 1 m)", ylabel="process wall time (s)", title="time vs volume")
    axes[1].set(xlabel="world volume (voxels, 1 m)", ylabel="peak RSS (GiB)", title="peak RSS vs volume")
    title = f"time vs path length ({path[0].label} m world)" if path else "time vs path length"
    axes[2].set(xlabel="start–goal distance (m)", ylabel="process wall time (s)", title=title)
    axes[2].margins(x=0.12, y=0.15)
    axes[2].set_ylim(bottom=0)
    for ax in axes[:2]:
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
        ax.yaxis.set_minor_formatter(FuncFormatter(lambda y, _: ""))
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    what = " and ".join(storages) + " world" + ("s" if len(storages) > 1 else "")
    fig.suptitle(f"Scaling of the {what} (issue #13): `ftastar plan` child process, 2-core machine", fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--storage", choices=STORAGES, default="sparse",
                    help="world layout, the scenario key world.storage (default sparse; dense = the #13 baseline)")
    ap.add_argument("--quick", action="store_true", help="3 volumes and 2 path lengths on a small world (< 2 min)")
    ap.add_argument("--max-gib", type=float, default=14.0,
                    help="skip dense worlds whose memory estimate passes this and kill a child whose resident "
                         "memory passes it, GiB (default 14: the machine has 24 GiB)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per row, the best wall is kept (default 1)")
    ap.add_argument("--budget", type=float, default=420.0, help="time budget of the volume series, s (default 420)")
    ap.add_argument("--timeout", type=float, default=150.0, help="kill a child after this, s (default 150)")
    ap.add_argument("--seed", type=int, default=1, help="generator seed (default 1)")
    ap.add_argument("--volumes", type=float, nargs="+", default=None, metavar="V",
                    help="world volumes to run, voxels (default 1e7 ... 1e10)")
    ap.add_argument("--plot", type=Path, default=None, help="write the figure here (PNG)")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="draw the dense rows recorded in this markdown file (docs/benchmarks.md) in the plot")
    ap.add_argument("--json", type=Path, default=None, help="write the raw rows here")
    ap.add_argument("--from-json", type=Path, default=None,
                    help="print the tables and plot from rows written by --json, without running")
    args = ap.parse_args(argv)
    if args.from_json:
        rows = [Row(**r) for r in json.loads(args.from_json.read_text(encoding="utf-8"))]
        report([r for r in rows if r.series == "volume"], [r for r in rows if r.series == "path"], args)
        return 0
    with tempfile.TemporaryDirectory(prefix="ftastar-scale-") as td:
        tmp = Path(td)
        warm, _ = make_world(1e6, 0, tmp / "warm.yaml", args.storage)
        for planner in PLANNERS:
            run_child(warm, planner, args.timeout)
        budget = Budget(args.budget)
        volumes = args.volumes or (QUICK_VOLUMES if args.quick else VOLUMES)
        vol = volume_series(volumes, args, tmp, budget)
        budget.end = time.perf_counter() + (60.0 if args.quick else 120.0)
        pth = path_series(QUICK_PATH_WORLD if args.quick else PATH_WORLD,
                          QUICK_PATH_DISTANCES_M if args.quick else PATH_DISTANCES_M, args, tmp, budget)
    if args.json:
        args.json.write_text(json.dumps([r.__dict__ for r in vol + pth], indent=1), encoding="utf-8")
    report(vol, pth, args)
    return 0


def report(vol: list[Row], pth: list[Row], args: argparse.Namespace) -> None:
    """Print the markdown tables; write the figure if asked."""
    storages = ", ".join(sorted({r.storage for r in vol + pth})) or args.storage
    print(f"Scaling ({storages}), {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"density {DENSITY_PER_1E6} obstacles per 10^6 m^3, half-extents {SIZE_RANGE_M} m, seed {args.seed}\n")
    print("### Against volume\n")
    print(table(vol, False))
    print("\n### Against path length\n")
    print(table(pth, True))
    if args.plot:
        plot(vol, pth, args.plot, baseline_rows(args.baseline) if args.baseline else ())
        print(f"\nwrote {args.plot}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
