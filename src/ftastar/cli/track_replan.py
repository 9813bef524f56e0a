"""``ftastar track --replan`` / ``--blind``: fly the sense-update-replan loop against the scenario's truth."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from ..errors import EXIT_NO_PATH, EXIT_OK, EXIT_TRACK, InputError
from ..formatting import fmt_point, fmt_value, jsonable
from ..outputs import atomic_path, make_output_dir, write_text
from .common import chatty, check_dir_option, check_file_option, float_value, show_progress


def add_replan_options(s: argparse.ArgumentParser) -> None:
    """The loop's options of ``track``."""
    g = s.add_argument_group("closed loop on a wrong map (issue #16; the scenario's truth: section is the real world)")
    x = g.add_mutually_exclusive_group()
    x.add_argument("--replan", action="store_true",
                   help="fly in the truth with the sonar on, update the map and replan when the path is blocked")
    x.add_argument("--blind", action="store_true",
                   help="fly the prior plan in the truth without sensing (the contrast to --replan)")
    g.add_argument("--sensor", metavar="PRESET",
                   help="sonar preset (fls-default, or see docs/sensors.md); the scenario's sensor: section "
                        "overrides fields")
    g.add_argument("--from-scratch", action="store_true",
                   help="replan with a fresh search each time instead of D* Lite repairs")
    g.add_argument("--replan-budget", type=float_value(positive=True), default=1.0, metavar="S",
                   help="wall-clock budget of one replan, s (default 1)")


def wants_loop(args: argparse.Namespace) -> bool:
    """True when ``track`` should fly the closed loop."""
    return any(bool(getattr(args, k, False)) for k in ("replan", "blind", "sensor", "from_scratch"))


def _check(args: argparse.Namespace) -> None:
    if args.planner and len(args.planner) > 1:
        raise InputError("--planner", "--replan/--blind fly one planner; got "
                                      f"{len(args.planner)} ({', '.join(args.planner)})")
    if (args.sensor or args.from_scratch) and not args.replan:
        raise InputError("--sensor" if args.sensor else "--from-scratch", "needs --replan")


def summary_lines(obj: dict) -> list[str]:
    """Human-readable lines of a loop flight (from ``ReplanFlight.to_dict``)."""
    if obj["reached_goal"]:
        head = f"reached goal   time {fmt_value(obj['time_to_goal_s'], ' s', 1)}"
    else:
        head = f"FAILED ({obj['reason']})   sim time {fmt_value(obj['sim_time_s'], ' s', 1)}"
    if obj["collided"]:
        head += (f"   first contact with the truth at t = {fmt_value(obj['collision_time_s'], ' s', 1)} "
                 f"{fmt_point(obj['collision_point'])}")
    rt = obj["replan_time_s"]
    me = obj.get("map_errors") or {}
    errs = ", ".join(f"{k[2:]} {me[k]}" for k in ("n_missing", "n_shifted", "n_scaled", "n_phantom") if me.get(k))
    return [
        f"  flown ({'replanning' if obj['replan'] else 'blind'}): {head}",
        f"  distance flown {fmt_value(obj['distance_flown_m'], ' m', 1)}   min clearance to the truth "
        f"{fmt_value(obj['min_clearance_flown_m'], ' m')} (hull radius {fmt_value(obj['body_radius_m'], ' m')})"
        f"   energy {fmt_value(obj['energy_j'], ' J', 0)}",
        f"  pings {obj['pings']}   sensed voxels {obj['sensed_voxels']}   replans {obj['replans']}"
        + (f"   replan time p50 {fmt_value(rt['p50'], ' s', 3)} p95 {fmt_value(rt['p95'], ' s', 3)}"
           f" max {fmt_value(rt['max'], ' s', 3)}" if obj["replans"] else ""),
        f"  map errors of the prior: {errs or 'none recorded'}"
        + (f"   refuted by the sonar: {len(obj['refuted_obstacles'])} of the chart's obstacles (index "
           + ", ".join(str(r["index"]) for r in obj["refuted_obstacles"]) + ")" if obj.get("refuted_obstacles") else ""),
    ]


def exit_code(obj: dict) -> int:
    """0 reached, 3 no path (first plan or after an update), 4 the vehicle failed (collision, timeout)."""
    if obj["reached_goal"]:
        return EXIT_OK
    if str(obj["reason"]).startswith("no path"):
        return EXIT_NO_PATH
    return EXIT_TRACK


def run_loop(args: argparse.Namespace, params: dict[str, Any]) -> int:
    """Prepare the scenario and its truth, fly the loop, print / write the results."""
    from ..autonomy import ReplanSettings, fly_with_replanning
    from ..pipeline import prepare
    from ..world.truth import build_truth_world, map_errors, prior_raw_world

    _check(args)
    check_dir_option(args.out, "--out", ("track.json",))
    check_file_option(args.html, "--html")
    t0 = time.perf_counter()
    setup = prepare(args.scenario, seed=args.seed, max_memory_bytes=_max_memory(args))
    base_dir = str(Path(setup.scenario.source_path).parent) if setup.scenario.source_path else None
    truth = build_truth_world(setup.scenario, base_dir=base_dir)
    if truth is None:  # no truth: the prior is right -- the loop still senses and never needs to replan
        truth = prior_raw_world(setup.scenario, base_dir)
    sensor = _sensor(args, setup)
    planner = args.planner[0] if args.planner else None
    settings = ReplanSettings(replan=bool(args.replan), planner=planner, params=params or None,
                              incremental=not args.from_scratch, budget_s=float(args.replan_budget),
                              goal_tolerance_m=float(args.goal_tolerance), sensor=sensor, seed=int(args.seed))
    progress = None
    if show_progress(args):
        def progress(t_s: float, note: str) -> None:
            print(f"\r  flying: t = {t_s:7.1f} s   {note}   ", end="", file=sys.stderr, flush=True)
    flight = fly_with_replanning(setup, truth, settings, progress=progress)
    if progress is not None:
        print(file=sys.stderr)
    flight.map_errors = map_errors(setup.scenario) if setup.scenario.truth is not None else None
    obj = flight.to_dict(with_history_samples=bool(args.out or args.html))
    obj.update(scenario=setup.scenario.name, planner=flight.prior_plan.planner,
               process_time_s=time.perf_counter() - t0)
    if args.json:
        print(json.dumps(jsonable({k: v for k, v in obj.items()}), allow_nan=False))
    elif chatty(args):
        print(f"scenario {obj['scenario']}   planner {obj['planner']}")
        for line in summary_lines(obj):
            print(line)
    wrote: list[Path] = []
    if args.out:
        out = make_output_dir(args.out, "--out")
        wrote.append(write_text(out / "track.json", json.dumps(jsonable(obj), indent=1, allow_nan=False), "--out"))
    if args.html:
        from ..viz.replan_report import write_replan_report

        with atomic_path(args.html, "--html") as tmp:
            write_replan_report(tmp, setup, truth, flight)
        wrote.append(Path(args.html))
    if wrote and chatty(args):
        print("wrote " + ", ".join(str(p) for p in wrote))
    return exit_code(obj)


def _max_memory(args: argparse.Namespace) -> Any:
    from .common import max_memory

    return max_memory(args)


def _sensor(args: argparse.Namespace, setup: Any) -> Any:
    from ..sensing import sensor_spec

    section = getattr(setup.scenario, "sensor", None)
    if args.sensor is None and section is None:
        return sensor_spec("fls-default")
    if section is None:
        return sensor_spec(args.sensor)
    value = dict(section) if isinstance(section, dict) else section.model_dump(exclude_none=True)
    if args.sensor is not None:
        value = {"preset": args.sensor, **value}
    return sensor_spec(value)
