"""``ftastar mission``: plan a mission file's legs, print the per-leg table, optionally fly and export it."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ..errors import EXIT_NO_PATH, EXIT_OK, InputError
from ..outputs import atomic_path, write_text
from .common import (
    add_export_tolerance,
    add_max_memory,
    add_quiet,
    add_seed,
    chatty,
    check_dir_option,
    export_tolerance,
    float_value,
    max_memory,
    output_dir,
)

NAME = "mission"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``mission`` command."""
    s = sub.add_parser(NAME, help="plan (and fly, export) a multi-leg mission file",
                       description="Plan every leg of a mission file (goto, survey, loiter, surface) from the start "
                                   "pose, print a per-leg table; see docs/missions.md.")
    s.add_argument("mission", help="mission YAML file (docs/missions.md)")
    s.add_argument("--planner", default=None, help="planner of the transits (default: the mission's, else improved-ft-astar)")
    add_seed(s)
    s.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    s.add_argument("--out", metavar="DIR", help="directory for mission.json and mission.png")
    s.add_argument("--export", action="append", metavar="PATH",
                   help="write the planned path (format by extension, docs/exports.md; repeatable); with --fly the "
                        "flight too, as PATH with .flight inserted")
    add_export_tolerance(s)
    s.add_argument("--fly", action="store_true",
                   help="fly the whole mission path on the vehicle model (LOS guidance + PID) after planning")
    s.add_argument("--goal-tolerance", type=float_value(positive=True), default=2.0, metavar="M",
                   help="with --fly: distance to the mission's last point that counts as arrived, m (default 2)")
    add_max_memory(s)
    add_quiet(s)
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    """Plan (and fly); exit 0 when every leg has a path, 3 when one has none, 4 when the flight failed."""
    from ..export import check_export_frame, check_export_paths, export_path_for, write_exports
    from ..mission import leg_table, load_mission, plan_prepared, prepare_mission

    check_dir_option(args.out, "--out", ("mission.json", "mission.png"))
    exports = check_export_paths(args.export)
    tolerance = export_tolerance(args)
    if args.fly:
        check_export_paths([export_path_for(p, "flight") for p in exports])
    t0 = time.perf_counter()
    mission = load_mission(args.mission)
    if args.planner is not None:
        mission = mission.model_copy(update={"planner": args.planner})
    ms = prepare_mission(mission, seed=args.seed, max_memory_bytes=max_memory(args))
    check_export_frame(exports, ms.frame)
    result = plan_prepared(ms)
    obj = result.to_json(with_samples=False)
    flight = None
    if args.fly and result.found and len(result.samples) > 1:
        from ..vehicle.report import fly_plan, track_summary

        flight = fly_plan(ms.setup, _flyable(result), args.goal_tolerance)
        obj["flight"] = track_summary(result.planner, flight, {})
        obj["flight"].pop("plan", None)
    obj["process_time_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(obj, allow_nan=False))
    elif not args.quiet:
        print(f"mission {result.name}   planner {result.planner}   planning {result.planning_time_s:.2f} s")
        print(leg_table(result))
        for leg in result.legs:
            if leg.message:
                print(f"  {leg.index} {leg.name}: {leg.message}")
        if flight is not None:
            from ..vehicle.report import summary_line

            print(summary_line(obj["flight"]))
    wrote: list[Path] = []
    if args.out:
        out = output_dir(args.out, "--out")
        wrote.append(write_text(out / "mission.json", json.dumps(result.to_json() | {"flight": obj.get("flight")},
                                                                 indent=1, allow_nan=False), "--out"))
        from ..viz.mission_plot import plot_mission

        with atomic_path(out / "mission.png", "--out") as tmp:
            plot_mission(result, tmp, flight=flight)
        wrote.append(out / "mission.png")
    if exports and len(result.samples):
        wrote += [Path(p) for p in write_exports(exports, result.export_track(), tolerance_m=tolerance)]
        if flight is not None:
            wrote += [Path(p) for p in write_exports([export_path_for(p, "flight") for p in exports],
                                                     result.flight_track(flight), tolerance_m=tolerance)]
    if wrote and chatty(args):
        print("wrote " + ", ".join(str(p) for p in wrote))
    if not result.found:
        return EXIT_NO_PATH
    if flight is not None and not flight.reached_goal:
        from ..errors import EXIT_TRACK

        return EXIT_TRACK
    return EXIT_OK


def _flyable(result):
    """The mission path as a PlanResult to fly: consecutive repeated samples (holds) dropped."""
    import numpy as np

    from ..planners import PlanResult

    S = result.samples
    keep = np.concatenate([[True], np.linalg.norm(np.diff(S, axis=0), axis=1) > 1e-9])
    return PlanResult("mission", "found", waypoints=S[result.waypoint & keep], samples=S[keep])


def is_mission_file(path: str) -> bool:
    """True when ``path`` is a YAML file whose top level has ``legs:`` (a mission, not a scenario)."""
    from ..yaml_io import load_yaml_file

    p = Path(path)
    if p.suffix.lower() not in (".yaml", ".yml") or not p.is_file():
        return False
    try:
        d = load_yaml_file(p)
    except InputError:
        return False  # the scenario loader reports the problem with the file
    return isinstance(d, dict) and "legs" in d


def fly_mission(args: argparse.Namespace) -> int:
    """``ftastar track MISSION``: plan and fly a whole mission (``ftastar mission MISSION --fly``)."""
    if getattr(args, "html", None):
        raise InputError("--html", "is not written for a mission; use --out DIR (mission.json, mission.png)")
    if args.planner and len(args.planner) > 1:
        raise InputError("--planner", f"a mission flies one planner; got {len(args.planner)} ({', '.join(args.planner)})")
    margs = argparse.Namespace(mission=args.scenario, planner=args.planner[0] if args.planner else None,
                               seed=args.seed, json=args.json, out=args.out, export=args.export, fly=True,
                               goal_tolerance=args.goal_tolerance, max_memory=args.max_memory, quiet=args.quiet,
                               export_tolerance=getattr(args, "export_tolerance", None))
    return run(margs)
