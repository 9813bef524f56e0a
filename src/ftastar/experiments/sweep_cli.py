"""Commands ``generate``, ``sweep`` and ``results`` (registered by :func:`add_commands`).

Also runnable on its own: ``python -m ftastar.experiments.sweep_cli sweep SPEC.yaml``
(same parser, same exit codes as ``ftastar``).
"""

from __future__ import annotations

import sys
from pathlib import Path

EXIT_OK, EXIT_FAIL, EXIT_INPUT, EXIT_NO_PATH = 0, 1, 2, 3


def _parse_shapes(text: str | None) -> dict | None:
    from ..errors import InputError

    if text is None:
        return None
    out = {}
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        name, _, w = part.partition("=")
        try:
            out[name.strip()] = float(w) if w else 1.0
        except ValueError:
            raise InputError("--shapes", f"expected name=weight[,name=weight...], got {text!r}") from None
    return out


# ------------------------------------------------------------------ generate
def cmd_generate(args) -> int:
    import yaml

    from ..errors import InputError
    from .generator import generate, params_from_dict, scenario_yaml

    d: dict = {}
    if args.params:
        p = Path(args.params)
        if not p.is_file():
            raise InputError("--params", f"{args.params!r} is not a file")
        d = yaml.safe_load(p.read_text()) or {}
        if not isinstance(d, dict):
            raise InputError("--params", "must be a YAML mapping of generator parameters")
    over = {"obstacles": args.obstacles, "size": tuple(args.size) if args.size else None,
            "resolution": args.resolution, "size_range": tuple(args.size_range) if args.size_range else None,
            "shapes": _parse_shapes(args.shapes), "density": args.density, "clutter": args.clutter,
            "clutter_radius_m": args.clutter_radius, "max_tries": args.max_tries, "check": args.check,
            "name": args.name}
    d.update({k: v for k, v in over.items() if v is not None})
    g = generate(params_from_dict(d, "generate"), args.seed)
    text = scenario_yaml(g.scenario)
    m = g.meta
    verdict = {True: "feasible", False: "INFEASIBLE (flagged feasible: false)", None: "not checked"}[m["feasible"]]
    note = (f"{g.scenario.name}: {m['n_obstacles']} obstacles, seed {m['seed']}, attempt {m['attempt']}, {verdict}"
            + (f", A* path {m['astar_length_m']:.1f} m" if m.get("astar_length_m") is not None else ""))
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        print(f"wrote {out}: {note}")
    else:
        sys.stdout.write(text)
        print(note, file=sys.stderr)
    return EXIT_NO_PATH if m["feasible"] is False else EXIT_OK


# ------------------------------------------------------------------ sweep
def cmd_sweep(args) -> int:
    from .sweep import run_sweep

    o = run_sweep(args.spec, db=args.db, workers=args.workers, scheduler=args.scheduler, timeout_s=args.timeout,
                  retry_failed=args.retry_failed, progress=not args.quiet, dry_run=args.dry_run)
    if args.dry_run:
        return EXIT_OK
    counts = ", ".join(f"{k} {v}" for k, v in sorted(o.counts.items(), key=lambda kv: -kv[1])) or "nothing new"
    print(f"sweep done: {o.planned} runs planned, {o.skipped} already stored, {o.new} new ({counts}); "
          f"{o.n_tasks} tasks in {o.elapsed_s:.1f} s (cluster start {o.startup_s:.1f} s, compute {o.compute_s:.1f} s) "
          f"-> {o.db}")
    return EXIT_OK


# ------------------------------------------------------------------ results
def cmd_results(args) -> int:
    from ..errors import InputError
    from .store import DEFAULT_SUMMARY_METRICS, ResultStore, export, format_summary, plot_results, summarize

    store = ResultStore(args.db, readonly=True)
    try:
        df = store.dataframe()
    finally:
        store.close()
    if args.planner:
        df = df[df["planner"].isin(args.planner)]
    if args.sweep:
        df = df[df["sweep"].isin(args.sweep)]
    if not len(df):
        raise InputError(args.db, "no runs match")
    metrics = DEFAULT_SUMMARY_METRICS
    if args.metrics:
        from .store import METRICS

        metrics = tuple(m.strip() for m in args.metrics.split(",") if m.strip())
        if metrics == ("all",):
            metrics = ("length_ratio", *METRICS, "expanded_nodes", "search_time_s", "total_time_s", "run_wall_s")
        bad = [m for m in metrics if m not in df.columns and m != "length_ratio"]
        if bad:
            raise InputError("--metrics", f"unknown metric(s) {', '.join(bad)}")
    did = False
    if args.export:
        export(df, args.export)
        print(f"wrote {args.export} ({len(df)} runs)")
        did = True
    if args.plot:
        plot_results(df, args.by, args.plot, title=args.title)
        print(f"wrote {args.plot}")
        did = True
    if args.summary or not did:
        s = summarize(df, args.by, metrics, bins=args.bins)
        if args.json:
            print(s.to_json(orient="records"))
        else:
            print(f"{len(df)} runs in {args.db}; success = found / (runs - infeasible); metrics over found paths")
            print(format_summary(s, args.by, metrics))
    return EXIT_OK


# ------------------------------------------------------------------ parsers
def add_commands(sub) -> None:
    s = sub.add_parser("generate", help="write a seeded random scenario of controllable difficulty")
    s.add_argument("--obstacles", type=int, help="number of obstacles (default 8)")
    s.add_argument("--size", type=float, nargs=3, metavar=("X", "Y", "Z"), help="world size, m (default 120 120 60)")
    s.add_argument("--resolution", type=float, help="voxel size, m (default 1)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--size-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="obstacle half-extent range, m (default 4 14)")
    s.add_argument("--shapes", help="shape weights, e.g. sphere=2,box=1,cylinder=0,ellipsoid=1")
    s.add_argument("--density", type=float, help="target obstacle volume fraction (overrides --obstacles)")
    s.add_argument("--clutter", type=float, help="fraction of obstacles placed near start and goal (0..1)")
    s.add_argument("--clutter-radius", type=float, help="metres (default 20)")
    s.add_argument("--max-tries", type=int, help="draws until a feasible world (default 10); then flagged infeasible")
    s.add_argument("--check", choices=["astar", "endpoints", "none"], help="feasibility check (default astar)")
    s.add_argument("--name", help="scenario name (default gen-<params hash>-s<seed>)")
    s.add_argument("--params", help="YAML file of generator parameters (flags override it)")
    s.add_argument("--out", help="scenario YAML to write (default: stdout)")
    s.set_defaults(func=cmd_generate)

    s = sub.add_parser("sweep", help="run a sweep spec on dask (resumes into the results DB)")
    s.add_argument("spec", help="sweep spec YAML (docs/sweeps.md)")
    s.add_argument("--db", default="results.sqlite", help="SQLite results store (default results.sqlite)")
    s.add_argument("--workers", type=int, help="local cluster worker processes (default: number of cores)")
    s.add_argument("--scheduler", help="address of a running dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--timeout", type=float, help="per-run time limit, s (default: the spec's timeout_s)")
    s.add_argument("--retry-failed", action="store_true", help="re-run stored error/timeout rows")
    s.add_argument("--dry-run", action="store_true", help="count runs and tasks, run nothing")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sweep)

    s = sub.add_parser("results", help="summarise, export or plot a results DB")
    s.add_argument("db")
    s.add_argument("--summary", action="store_true", help="print the summary table (default when nothing else asked)")
    s.add_argument("--by", default="n_obstacles", help="difficulty column to group by (default n_obstacles)")
    s.add_argument("--bins", type=int, help="bin a continuous difficulty into this many quantile bins")
    s.add_argument("--metrics", help="comma-separated metrics (or 'all'); default length_ratio,length_m,...")
    s.add_argument("--planner", action="append", help="only these planners (repeatable)")
    s.add_argument("--sweep", action="append", help="only rows of these sweep names (repeatable)")
    s.add_argument("--export", help="write all rows to .parquet or .csv")
    s.add_argument("--plot", help="write a PNG: success rate and metric spread vs difficulty per planner")
    s.add_argument("--title", help="plot title")
    s.add_argument("--json", action="store_true", help="summary as JSON records")
    s.set_defaults(func=cmd_results)


def build_parser():
    from ..cli.main import _Parser

    p = _Parser(prog="ftastar", description="ftastar generate / sweep / results")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    add_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    import signal

    args = build_parser().parse_args(argv)

    def _term(signum, frame):  # SIGTERM ends like Ctrl-C: close the cluster, keep the DB consistent
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    from ..cli.main import dispatch

    return dispatch(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
