"""``ftastar sweep``: run a sweep spec on dask, resuming into the results database."""

from __future__ import annotations

import argparse
import os

from ..errors import EXIT_OK, InputError
from .common import add_quiet, check_file_option, float_value, int_value, show_progress

NAME = "sweep"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``sweep`` command."""
    s = sub.add_parser(NAME, help="run a sweep spec on dask (resumes into the results DB)",
                       description="Run every (scenario, planner, seed) of a sweep spec; rows already stored are "
                                   "skipped.")
    s.add_argument("spec", help="sweep spec YAML (docs/sweeps.md)")
    s.add_argument("--db", default="results.sqlite", metavar="FILE",
                   help="SQLite results store (default results.sqlite)")
    s.add_argument("--workers", type=int_value(), metavar="N",
                   help="local cluster worker processes, 1 .. number of cores (default: number of cores)")
    s.add_argument("--scheduler", help="address of a running dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--timeout", type=float_value(positive=True), metavar="S",
                   help="per-run time limit, s (finite, > 0; default: the spec's timeout_s)")
    s.add_argument("--retry-failed", action="store_true", help="re-run stored error/timeout rows")
    s.add_argument("--dry-run", action="store_true", help="count runs and tasks, run nothing")
    add_quiet(s)
    s.set_defaults(func=run)
    return s


def check_workers(workers: int | None) -> None:
    """Refuse a worker count outside 1 .. ``os.cpu_count()`` (more processes than cores only thrash)."""
    if workers is None:
        return
    cores = os.cpu_count() or 1
    if workers < 1:
        raise InputError("--workers", f"must be >= 1 (got {workers}); this machine has {cores} cores")
    if workers > cores:
        raise InputError("--workers", f"{workers} is more than the {cores} cores of this machine; give 1 to {cores}")


def run(args: argparse.Namespace) -> int:
    """Run the sweep; exit 0 when it completed (failed runs are stored as rows, not an exit code).

    ``--quiet`` drops the progress bar; the sweep's log lines and its closing summary line
    (scripts read the counts from it) are still printed.
    """
    from ..experiments.sweep import run_sweep

    check_workers(args.workers)
    if not args.dry_run:
        check_file_option(args.db, "--db")
    o = run_sweep(args.spec, db=args.db, workers=args.workers, scheduler=args.scheduler, timeout_s=args.timeout,
                  retry_failed=args.retry_failed, progress=show_progress(args), dry_run=args.dry_run)
    if args.dry_run:
        return EXIT_OK
    counts = ", ".join(f"{k} {v}" for k, v in sorted(o.counts.items(), key=lambda kv: -kv[1])) or "nothing new"
    print(f"sweep done: {o.planned} runs planned, {o.skipped} already stored, {o.new} new ({counts}); "
          f"{o.n_tasks} tasks in {o.elapsed_s:.1f} s (cluster start {o.startup_s:.1f} s, compute {o.compute_s:.1f} s) "
          f"-> {o.db}")
    return EXIT_OK
