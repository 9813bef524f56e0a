"""``ftastar`` command line: plan, scenarios, voxelbench, ...

Exit codes: 0 success (path found), 2 bad input, 3 no path exists,
4 vehicle failed to follow the path (``track``), 1 other failures
(e.g. a benchmark mismatch).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_FAIL, EXIT_INPUT, EXIT_NO_PATH, EXIT_TRACK = 0, 1, 2, 3, 4


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.print_usage(sys.stderr)
        print(f"ftastar: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_INPUT)


def _params(pairs: list[str] | None) -> dict:
    """``--param key=value`` pairs, values parsed as YAML scalars."""
    import yaml

    from ..errors import InputError

    out = {}
    for p in pairs or []:
        if "=" not in p:
            raise InputError("--param", f"expected key=value, got {p!r}")
        k, v = p.split("=", 1)
        out[k.strip()] = yaml.safe_load(v)
    return out


def _write_json(path: Path, obj) -> None:
    path.write_text(json.dumps(obj, indent=1, allow_nan=False))


# ---------------------------------------------------------------- commands
def cmd_scenarios(args) -> int:
    from ..world.scenario import bundled_names, load_scenario

    for name in bundled_names():
        sc = load_scenario(name)
        print(f"{name:14s} {sc.description}")
    return EXIT_OK


def cmd_plan(args) -> int:
    from ..pipeline import prepare, result_json, run

    t0 = time.perf_counter()
    setup = prepare(args.scenario, seed=args.seed)
    result, metrics = run(setup, args.planner, _params(args.param))
    obj = result_json(setup, result, metrics)
    obj["process_time_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(obj, allow_nan=False))
    else:
        _print_summary(obj)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / "result.json", obj)
        from ..viz.scene import plot_scene

        paths = {result.planner: result.samples} if result.found else {}
        plot_scene(setup.world, paths, setup.problem.start_m, setup.problem.goal_m,
                   title=f"{setup.scenario.name}: {result.planner}", out_path=out / "scene.png")
        if not args.json:
            print(f"wrote {out / 'result.json'} and {out / 'scene.png'}")
    if args.html:
        from ..viz.html_report import write_report

        write_report(args.html, setup, {result.planner: (result, metrics)})
    return EXIT_OK if result.found else EXIT_NO_PATH


def _fmt(v, unit="", nd=2):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}f}{unit}"
    return f"{v}{unit}"


def _print_summary(o: dict) -> None:
    print(f"scenario {o['scenario']}   planner {o['planner']}")
    if not o["found"]:
        print(f"no path ({o['status']}): {o['message']}   expanded {o['expanded_nodes']}   search {o['search_time_s']:.3f} s")
        return
    print(f"  length {_fmt(o['length_m'], ' m', 1)}   waypoints {o['n_waypoints']}   turning points {o['turning_points']}"
          f"   expanded nodes {o['expanded_nodes']}")
    print(f"  min clearance {_fmt(o['min_clearance_m'], ' m')}   mean clearance {_fmt(o['mean_clearance_m'], ' m', 1)}"
          f"   max turn {_fmt(o['max_turn_angle_deg'], ' deg', 1)}   max pitch {_fmt(o['max_pitch_deg'], ' deg', 1)}")
    t = o["world_timings_s"]
    print(f"  time: world {t.get('rasterize_s', 0):.2f} s + inflation {t.get('inflate_s', 0):.2f} s"
          f"   search {o['search_time_s']:.3f} s   planner total {o['total_time_s']:.3f} s"
          f"   process {o['process_time_s']:.2f} s")


def cmd_voxelbench(args) -> int:
    from ..experiments.voxelbench import run_voxelbench

    def show(row):
        if not args.json:
            flag = "ok" if row["match"] else "MISMATCH"
            print(f"{row['index']:6d} cost {row['cost'] if row['cost'] is not None else float('nan'):12.6f} "
                  f"optimal {row['optimal']:12.6f} {flag:8s} expanded {row['expanded']:9d} "
                  f"time {row['search_time_s']:.4f} s", flush=True)

    res = run_voxelbench(args.map, args.scen, args.limit, args.stride, on_result=show)
    s = res["summary"]
    if args.json:
        print(json.dumps(res))
    else:
        print(f"SUMMARY scenarios={s['scenarios']} mismatches={s['mismatches']} total_search_s={s['total_search_s']:.6f} "
              f"expanded={s['expanded']} exp_per_s={s['exp_per_s']:.0f}")
    return EXIT_OK if s["mismatches"] == 0 else EXIT_FAIL


# ------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ftastar", description="Safe, smooth 3D path planning for AUVs (FT-A* and baselines).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("scenarios", help="list the bundled scenarios")
    s.set_defaults(func=cmd_scenarios)

    s = sub.add_parser("plan", help="plan one scenario")
    s.add_argument("scenario", nargs="?", default="paper-6", help="YAML file or bundled name (default paper-6)")
    s.add_argument("--planner", default=None, help="planner name (default: the scenario's planner section)")
    s.add_argument("--param", action="append", metavar="KEY=VALUE", help="planner parameter (repeatable)")
    s.add_argument("--seed", type=int, default=0, help="seed for stochastic planners")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--out", help="directory for result.json and scene.png")
    s.add_argument("--html", help="write a self-contained interactive HTML report")
    s.set_defaults(func=cmd_plan)

    s = sub.add_parser("voxelbench", help="verify A* on a MovingAI .3dmap/.3dscen benchmark")
    s.add_argument("map")
    s.add_argument("scen")
    s.add_argument("--limit", type=int, default=None)
    s.add_argument("--stride", type=int, default=1)
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_voxelbench)

    from . import extra

    extra.add_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    return dispatch(build_parser().parse_args(argv))


def dispatch(args) -> int:
    """Run a parsed command: a user mistake prints one line and exits 2, Ctrl-C exits 130."""
    from ..errors import InputError

    try:
        return int(args.func(args))
    except InputError as err:
        print(f"ftastar: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("ftastar: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
