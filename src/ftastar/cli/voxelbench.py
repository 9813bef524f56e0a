"""``ftastar voxelbench``: verify the A* kernel on a MovingAI .3dmap/.3dscen benchmark."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..errors import EXIT_FAIL, EXIT_OK
from .common import add_quiet, int_value

NAME = "voxelbench"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``voxelbench`` command."""
    s = sub.add_parser(NAME, help="verify A* on a MovingAI .3dmap/.3dscen benchmark",
                       description="Run A* on every (or every STRIDE-th) problem of a MovingAI voxel benchmark "
                                   "and compare its cost with the published optimum.")
    s.add_argument("map", help="MovingAI .3dmap voxel map file")
    s.add_argument("scen", help="MovingAI .3dscen scenario file for that map")
    s.add_argument("--limit", type=int_value(minimum=1), default=None, metavar="N",
                   help="run at most N problems (>= 1; default all)")
    s.add_argument("--stride", type=int_value(minimum=1), default=1, metavar="K",
                   help="run every K-th problem (>= 1; default 1)")
    s.add_argument("--json", action="store_true", help="print one JSON object (rows and summary)")
    add_quiet(s)
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    """Run the benchmark; exit 0 when every cost matches the optimum, 1 on a mismatch."""
    from ..experiments.voxelbench import run_voxelbench

    def show(row: dict[str, Any]) -> None:
        if not args.json and not args.quiet:
            flag = "ok" if row["match"] else "MISMATCH"
            print(f"{row['index']:6d} cost {row['cost'] if row['cost'] is not None else float('nan'):12.6f} "
                  f"optimal {row['optimal']:12.6f} {flag:8s} expanded {row['expanded']:9d} "
                  f"time {row['search_time_s']:.4f} s", flush=True)

    res = run_voxelbench(args.map, args.scen, args.limit, args.stride, on_result=show)
    s = res["summary"]
    if args.json:
        print(json.dumps(res))
    elif not args.quiet:
        print(f"SUMMARY scenarios={s['scenarios']} mismatches={s['mismatches']} "
              f"total_search_s={s['total_search_s']:.6f} expanded={s['expanded']} exp_per_s={s['exp_per_s']:.0f}")
    return EXIT_OK if s["mismatches"] == 0 else EXIT_FAIL
