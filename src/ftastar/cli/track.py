"""``ftastar track``: plan, then fly the path on the 4-DOF vehicle model (LOS guidance + PID)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..outputs import atomic_path
from .common import (
    add_export,
    add_help_params,
    add_max_memory,
    add_quiet,
    add_seed,
    chatty,
    check_dir_option,
    check_exports,
    check_exports_frame,
    check_file_option,
    export_tolerance,
    float_value,
    max_memory,
    output_dir,
    parse_params,
    print_help_params,
    staging_dir,
)
from .plan import print_summary
from .track_replan import add_replan_options, run_loop, wants_loop

NAME = "track"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``track`` command."""
    s = sub.add_parser(NAME, help="plan, then fly the path on the vehicle model (LOS guidance + PID)",
                       description="Plan a scenario, then fly the path on the 4-DOF vehicle model.")
    s.add_argument("scenario", nargs="?", default="paper-6",
                   help="YAML scenario file, bundled name (default paper-6), or a mission file (flown whole)")
    s.add_argument("--planner", action="append",
                   help="planner (repeat to compare several; the first decides the exit code)")
    s.add_argument("--param", action="append", metavar="KEY=VALUE",
                   help="planner parameter, the value parsed as YAML (single --planner only; repeatable)")
    add_seed(s)
    s.add_argument("--goal-tolerance", type=float_value(positive=True), default=2.0, metavar="M",
                   help="distance to the goal that counts as reached, m (finite, > 0; default 2)")
    s.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    s.add_argument("--out", metavar="DIR", help="directory for track.json, trajectory.csv and plots")
    s.add_argument("--html", metavar="FILE", help="write a self-contained interactive HTML report")
    add_export(s, "the flown trajectory to FILE and the plan to FILE with '.plan' before the extension "
                  "(several planners: '.PLANNER' inserted too)")
    add_help_params(s)
    add_max_memory(s)
    add_quiet(s)
    add_replan_options(s)
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    """Plan and fly; exit 0 when the goal was reached, 3 with no path, 4 when the vehicle failed."""
    from ..pipeline import prepare, result_json
    from ..pipeline import run as run_planner
    from ..vehicle.report import fly_plan, summary_line, track_exit_code, track_summary, write_track_files

    if args.param and args.planner and len(args.planner) > 1:
        raise InputError("--param", f"applies to a single --planner; got {len(args.planner)} planners "
                                    f"({', '.join(args.planner)})")
    if args.help_params:
        return print_help_params(args)
    params = parse_params(args.param)
    if wants_loop(args):
        return run_loop(args, params)
    from .mission import fly_mission, is_mission_file

    if is_mission_file(args.scenario):  # a mission file: plan and fly all of it (ftastar mission --fly)
        if params:
            raise InputError("--param", "is not taken with a mission file (the mission's planner section sets them)")
        return fly_mission(args)
    check_dir_option(args.out, "--out", ("track.json", "trajectory.csv", "tracking_3d.png", "heading.png",
                                         "cross_track.png"))
    check_file_option(args.html, "--html")
    exports = check_exports(args.export)
    tolerance = export_tolerance(args)
    names = args.planner or [None]
    for n in names if exports else []:  # the files track_export_paths will write, checked before any work
        flown, planned = track_export_paths(exports, n, len(names))
        check_exports([str(p) for p in flown + planned])
    t0 = time.perf_counter()
    setup = prepare(args.scenario, seed=args.seed, max_memory_bytes=max_memory(args))
    check_exports_frame(exports, setup)
    planners = args.planner or [setup.scenario.planner.name]
    runs: dict[str, tuple[Any, Any, dict[str, Any]]] = {}
    for name in planners:
        result, metrics = run_planner(setup, name, params if len(planners) == 1 else None)
        plan = result_json(setup, result, metrics, with_samples=False)
        # flown at the speed the path was planned for, with the scenario's controller settings
        # ... in the scenario's current, if it has one (departure at t = 0 of the current's clock)
        tr = fly_plan(setup, result, args.goal_tolerance, current=setup.current) if result.found else None
        runs[name] = (result, tr, track_summary(name, tr, plan))
    main_name = planners[0]
    result, tr, obj = runs[main_name]
    obj["process_time_s"] = time.perf_counter() - t0
    if len(planners) > 1:
        obj["compared"] = {n: o for n, (_, _, o) in runs.items() if n != main_name}
    if args.json:
        print(json.dumps(obj, allow_nan=False))
    elif not args.quiet:
        for _n, (_, t, o) in runs.items():
            print_summary({**o["plan"], "process_time_s": obj["process_time_s"]})
            if t is None:
                continue
            print(summary_line(o))
    wrote: list[Path] = []
    if args.out:
        out = output_dir(args.out, "--out")
        from ..world.frames import frame_of

        wrote += write_track_files(out, obj, {n: t for n, (_, t, _) in runs.items() if t is not None}, main=main_name,
                                   frame=frame_of(setup))
        from ..viz.tracking import plot_tracking

        with staging_dir(out, "--out") as stage:
            files = plot_tracking(setup, {n: (r, t) for n, (r, t, _) in runs.items() if t is not None}, stage)
        wrote += [out / Path(f).name for f in files]
    if args.html:
        from ..viz.html_report import write_report

        with atomic_path(args.html, "--html") as tmp:
            write_report(tmp, setup, {n: (r, o["plan"]) for n, (r, _, o) in runs.items()},
                         flown={n: t for n, (_, t, _) in runs.items() if t is not None})
        wrote.append(Path(args.html))
    if exports:
        from ..export import track_of_flight, track_of_plan, write_exports

        for n, (r, t, _) in runs.items():
            if t is None:
                continue
            flown, planned = track_export_paths(exports, n, len(planners))
            wrote += [Path(f) for f in write_exports(flown, track_of_flight(setup, r, t), tolerance_m=tolerance)]
            wrote += [Path(f) for f in write_exports(planned, track_of_plan(setup, r), tolerance_m=tolerance)]
    if wrote and chatty(args):
        print("wrote " + ", ".join(str(p) for p in wrote))
    return track_exit_code(result.found, obj)


def track_export_paths(paths: list[Path], planner: str | None, n_planners: int) -> tuple[list[Path], list[Path]]:
    """The files ``track --export`` writes for one planner: (flown trajectory, plan).

    ``trip.gpx`` -> ``trip.gpx`` (flight) and ``trip.plan.gpx`` (plan); with several
    planners the planner's name is inserted first: ``trip.astar.gpx``, ``trip.astar.plan.gpx``.
    """
    from ..export import export_path_for

    base = [export_path_for(p, planner) if n_planners > 1 else Path(p) for p in paths]
    return base, [export_path_for(p, "plan") for p in base]
