"""``ftastar plan``: plan one scenario, print a summary or JSON, optionally write result files."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from ..errors import EXIT_NO_PATH, EXIT_OK
from ..formatting import fmt_value
from ..outputs import atomic_path, write_text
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
    max_memory,
    output_dir,
    parse_params,
    print_help_params,
)

NAME = "plan"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``plan`` command."""
    s = sub.add_parser(NAME, help="plan one scenario", description="Plan one scenario and report the path.")
    s.add_argument("scenario", nargs="?", default="paper-6", help="YAML file or bundled name (default paper-6)")
    s.add_argument("--planner", default=None, help="planner name (default: the scenario's planner section)")
    s.add_argument("--param", action="append", metavar="KEY=VALUE",
                   help="planner parameter, the value parsed as YAML (repeatable)")
    add_seed(s)
    s.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    s.add_argument("--out", metavar="DIR", help="directory for result.json and scene.png")
    s.add_argument("--html", metavar="FILE", help="write a self-contained interactive HTML report")
    add_export(s, "the planned path (every sample, waypoints flagged)")
    add_help_params(s)
    add_max_memory(s)
    add_quiet(s)
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    """Plan, print, write; exit 0 when a path was found, 3 when not."""
    from ..pipeline import prepare, result_json
    from ..pipeline import run as run_planner

    if args.help_params:
        return print_help_params(args)
    params = parse_params(args.param)
    check_dir_option(args.out, "--out", ("result.json", "scene.png"))
    check_file_option(args.html, "--html")
    exports = check_exports(args.export)
    tolerance = export_tolerance(args)
    t0 = time.perf_counter()
    setup = prepare(args.scenario, seed=args.seed, max_memory_bytes=max_memory(args))
    check_exports_frame(exports, setup)
    result, metrics = run_planner(setup, args.planner, params)
    obj = result_json(setup, result, metrics)
    obj["process_time_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(obj, allow_nan=False))
    elif not args.quiet:
        print_summary(obj)
    wrote: list[Path] = []
    if args.out:
        out = output_dir(args.out, "--out")
        wrote.append(write_text(out / "result.json", json.dumps(obj, indent=1, allow_nan=False), "--out"))
        from ..viz.scene import plot_scene

        paths = {result.planner: result.samples} if result.found else {}
        with atomic_path(out / "scene.png", "--out") as tmp:
            plot_scene(setup.world, paths, setup.problem.start_m, setup.problem.goal_m,
                       title=f"{setup.scenario.name}: {result.planner}", out_path=tmp, current=setup.current)
        wrote.append(out / "scene.png")
    if args.html:
        from ..viz.html_report import write_report

        with atomic_path(args.html, "--html") as tmp:
            write_report(tmp, setup, {result.planner: (result, metrics)})
        wrote.append(Path(args.html))
    if exports and result.found:
        from ..export import track_of_plan, write_exports

        wrote += [Path(f) for f in write_exports(exports, track_of_plan(setup, result), tolerance_m=tolerance)]
    if wrote and chatty(args):
        print("wrote " + ", ".join(str(p) for p in wrote))
    return EXIT_OK if result.found else EXIT_NO_PATH


def print_summary(o: dict[str, Any]) -> None:
    """Print the human-readable summary of a :func:`ftastar.pipeline.result_json` object.

    The "world" time is the whole world build (``world_timings_s["world_total_s"]``: vehicle,
    rasterisation, inflation, terrain, endpoint checks); inflation is shown as its part.
    """
    print(f"scenario {o['scenario']}   planner {o['planner']}")
    if not o["found"]:
        print(f"no path ({o['status']}): {o['message']}   expanded {o['expanded_nodes']}   "
              f"search {o['search_time_s']:.3f} s")
        return
    print(f"  length {fmt_value(o['length_m'], ' m', 1)}   waypoints {o['n_waypoints']}   turning points "
          f"{o['turning_points']}   expanded nodes {o['expanded_nodes']}")
    print(f"  min clearance {fmt_value(o['min_clearance_m'], ' m')}   mean clearance "
          f"{fmt_value(o['mean_clearance_m'], ' m', 1)}   max turn {fmt_value(o['max_turn_angle_deg'], ' deg', 1)}"
          f"   max pitch {fmt_value(o['max_pitch_deg'], ' deg', 1)}")
    if o.get("objective", "distance") != "distance" or (o.get("max_current_m_s") or 0) > 0:
        feasible = o.get("stats", {}).get("travel_feasible", True)
        print(f"  objective {o.get('objective', 'distance')}   travel time {fmt_value(o.get('travel_time_s'), ' s', 1)}"
              f"   energy {fmt_value((o.get('energy_j') or 0) / 1e3, ' kJ', 1)}   max current "
              f"{fmt_value(o.get('max_current_m_s'), ' m/s', 2)}" + ("" if feasible else "   (cannot be flown in the current)"))
    t = o["world_timings_s"]
    world_s = t.get("world_total_s", t.get("rasterize_s", 0.0))
    print(f"  time: world {world_s:.2f} s (of which inflation {t.get('inflate_s', 0):.2f} s)"
          f"   search {o['search_time_s']:.3f} s   planner total {o['total_time_s']:.3f} s"
          f"   process {o['process_time_s']:.2f} s")
