"""Commands beyond plan/voxelbench: track, generate, sweep, results, compare."""

from __future__ import annotations

import json
import time
from pathlib import Path


def cmd_track(args) -> int:
    from ..pipeline import prepare, result_json, run
    from ..vehicle.report import check_goal_tolerance, fly_plan, summary_line, track_exit_code, track_summary, write_track_files
    from .main import _params, _print_summary

    t0 = time.perf_counter()
    check_goal_tolerance(args.goal_tolerance)
    setup = prepare(args.scenario, seed=args.seed)
    planners = args.planner or [setup.scenario.planner.name]
    runs = {}
    for name in planners:
        result, metrics = run(setup, name, _params(args.param) if len(planners) == 1 else None)
        plan = result_json(setup, result, metrics, with_samples=False)
        tr = fly_plan(setup, result, args.goal_tolerance) if result.found else None
        runs[name] = (result, tr, track_summary(name, tr, plan))
    main_name = planners[0]
    result, tr, obj = runs[main_name]
    obj["process_time_s"] = time.perf_counter() - t0
    if len(planners) > 1:
        obj["compared"] = {n: o for n, (_, _, o) in runs.items() if n != main_name}
    if args.json:
        print(json.dumps(obj, allow_nan=False))
    else:
        for _n, (_, t, o) in runs.items():
            _print_summary({**o["plan"], "process_time_s": obj["process_time_s"]})
            if t is None:
                continue
            print(summary_line(o))
    if args.out:
        out = Path(args.out)
        write_track_files(out, obj, {n: t for n, (_, t, _) in runs.items() if t is not None}, main=main_name)
        from ..viz.tracking import plot_tracking

        plot_tracking(setup, {n: (r, t) for n, (r, t, _) in runs.items() if t is not None}, out)
    if args.html:
        from ..viz.html_report import write_report

        write_report(args.html, setup, {n: (r, o["plan"]) for n, (r, _, o) in runs.items()},
                     flown={n: t for n, (_, t, _) in runs.items() if t is not None})
    return track_exit_code(result.found, obj)


def add_commands(sub) -> None:
    s = sub.add_parser("track", help="plan, then fly the path on the vehicle model (LOS guidance + PID)")
    s.add_argument("scenario", nargs="?", default="paper-6")
    s.add_argument("--planner", action="append", help="planner (repeat to compare several; the first decides the exit code)")
    s.add_argument("--param", action="append", metavar="KEY=VALUE", help="planner parameter (single planner only)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--goal-tolerance", type=float, default=2.0, help="metres (default 2)")
    s.add_argument("--json", action="store_true")
    s.add_argument("--out", help="directory for track.json and plots")
    s.add_argument("--html", help="write a self-contained interactive HTML report")
    s.set_defaults(func=cmd_track)
    from ..experiments.sweep_cli import add_commands as add_sweep_commands

    add_sweep_commands(sub)
    try:
        from ..experiments.compare import add_command as add_compare
    except ImportError:  # pragma: no cover
        return
    add_compare(sub)
