"""``ftastar compare``: run planners on scenarios and write the paper's Table 4 and Figures 9-11."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import EXIT_FAIL, EXIT_OK, InputError
from ..outputs import atomic_path
from .common import add_quiet, chatty, check_dir_option, check_file_option, int_value, show_progress

NAME = "compare"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``compare`` command."""
    s = sub.add_parser(NAME, help="run planners on scenarios: the paper's Table 4 and Figures 9-11",
                       description="Run every planner on every scenario; write table4.md/.csv, compare.json "
                                   "and the figures.")
    s.add_argument("scenarios", nargs="*", help="YAML files or bundled names (default: paper-6 paper-8 paper-10)")
    s.add_argument("--planners", nargs="+", help="planner names (default: all of the paper's)")
    s.add_argument("--seeds", type=int_value(minimum=1), default=5, metavar="N",
                   help="seeds per stochastic planner (>= 1; default 5)")
    s.add_argument("--out", default="out/compare", metavar="DIR", help="output directory (default out/compare)")
    s.add_argument("--html", metavar="FILE", help="also write a self-contained interactive HTML report")
    add_quiet(s)
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    """Compare; exit 0, or 1 when a path was found to collide."""
    from ..experiments.compare import PAPER_PLANNERS, PAPER_SCENARIOS, run_compare, write_figures, write_tables
    from ..planners import planner_names

    known = planner_names()
    planners = args.planners or [p for p in PAPER_PLANNERS if p in known]
    for p in planners:
        if p not in known and not p.startswith(("ompl:", "ompl-kino:")):
            raise InputError("--planners", f"unknown planner {p!r}; available: {', '.join(known)}, ompl:<Name>, "
                             "ompl-kino:<Name>")
    out = check_dir_option(args.out, "--out", ("table4.csv", "table4.md", "compare.json"))
    assert out is not None
    check_file_option(args.html, "--html")
    t0 = time.perf_counter()
    cells = run_compare(args.scenarios or PAPER_SCENARIOS, planners, args.seeds, progress=show_progress(args))
    md, csvp = write_tables(cells, out, args.seeds, "--out")
    figs = write_figures(cells, out, "--out")
    if chatty(args):
        print(md.read_text())
        print(f"wrote {md}, {csvp}, " + ", ".join(str(f) for f in figs) + f"  ({time.perf_counter() - t0:.1f} s)")
    if args.html:
        from ..viz.html_report import write_report

        setups = {c.scenario: c.setup for c in cells}
        with atomic_path(args.html, "--html") as tmp:
            write_report(tmp, [(setups[sc], {c.planner: (c.best, c.runs[0]) for c in cells
                                             if c.scenario == sc and c.best is not None}, None)
                               for sc in setups])
        if chatty(args):
            print(f"wrote {Path(args.html)}")
    bad = [c for c in cells if not c.summary()["collision_free"]]
    return EXIT_FAIL if bad else EXIT_OK
