"""The sweep client: connect to (or start) a dask cluster, submit the tasks, commit rows, stop cleanly.

:func:`run_sweep` skips run keys already in the store (resume), submits the
rest, commits every finished task's rows as it completes
(:mod:`ftastar.experiments.store`) and shows a tqdm bar.  Dask re-runs tasks
whose worker died (``distributed.scheduler.allowed-failures``); a task that
killed too many workers is recorded as ``error`` rows.

Stopping: a KeyboardInterrupt (Ctrl-C, or :class:`ftastar.errors.Interrupted`
raised for SIGTERM) in the main thread closes the client and the cluster and
marks the sweep ``interrupted`` in the store; a rerun resumes it.  The local
cluster's processes are started with SIGINT blocked (and
:class:`~.plugin.IgnoreSigint` makes workers ignore it), so a Ctrl-C sent to the terminal's whole
process group stops only the client: workers and
planning children never print KeyboardInterrupt tracebacks, they are stopped by
their parents.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import signal
import sys
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import InputError, Interrupted
from ...formatting import clip_message
from ..store import FAILED, ResultStore
from .expand import check_size, plan_sweep
from .runner import warm_planners, warm_runners
from .spec import load_spec
from .tasks import execute_task, failed_task

STATUSES = ("found", "no_path", "limit", "failed", "error", "timeout", "infeasible")
#: how long to wait for a ``--scheduler`` to answer, s
CONNECT_TIMEOUT_S = 5.0
#: the address forms ``--scheduler`` accepts: [protocol://]host:port
SCHEDULER_PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx")
_ADDRESS = re.compile(r"^(?:(?P<proto>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})$")


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: runs planned, skipped (stored), new; status counts; times, s."""

    planned: int
    skipped: int
    new: int
    counts: dict
    elapsed_s: float
    compute_s: float
    startup_s: float
    n_tasks: int
    db: str


# A local cluster whose housekeeping stays out of the planners' way: the tasks sit blocked on a
# pipe, so the worker's statistical profiler, 20 ms event-loop ticks and 100 ms memory checks
# would only burn CPU the planning children could use (about 5 % of a core per worker).
LIGHT_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "200ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}


def check_scheduler_address(address: str) -> str:
    """Return ``address`` if it has the form ``[protocol://]host:port``; else InputError naming ``--scheduler``."""
    m = _ADDRESS.match(address.strip())
    problem = None
    if m is None:
        problem = "expected an address like tcp://host:8786 ([protocol://]host:port)"
    elif m["proto"] is not None and m["proto"] not in SCHEDULER_PROTOCOLS:
        problem = f"unknown protocol {m['proto']!r}; use one of {', '.join(SCHEDULER_PROTOCOLS)}"
    elif not 1 <= int(m["port"]) <= 65535:
        problem = f"port {m['port']} is not in 1..65535"
    if problem:
        raise InputError("--scheduler", clip_message(f"{address!r}: {problem}"))
    return address.strip()


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Start a local cluster meanwhile: its processes never see SIGINT; a Ctrl-C meanwhile is raised after.

    SIGINT is blocked in this (main) thread, so the cluster's threads -- and the
    worker processes they spawn, and those workers' planning children -- inherit
    the block: the terminal's Ctrl-C, sent to the whole process group, reaches
    only the client.  A Ctrl-C that arrives meanwhile is only noted, and raised
    as KeyboardInterrupt once the cluster is fully up (not in the middle of its
    start).  multiprocessing's resource tracker is started first because
    starting it unblocks SIGINT in the thread that does.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    noted: list[int] = []

    def _note(signum: int, frame: Any) -> None:
        noted.append(signum)

    prev = signal.signal(signal.SIGINT, _note)
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)  # a pending Ctrl-C reaches _note here
        signal.signal(signal.SIGINT, prev)
    if noted:
        raise Interrupted(signal.SIGINT)


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT meanwhile (shutdown: a second Ctrl-C must not cut it short)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    prev = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, prev)


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """While a sweep runs, SIGTERM raises :class:`Interrupted` (unless the program already handles it)."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGTERM) != signal.SIG_DFL:
        yield
        return

    def _term(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    signal.signal(signal.SIGTERM, _term)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _connect(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s"), None
        except (OSError, TimeoutError) as err:
            raise InputError("--scheduler", clip_message(
                f"no dask scheduler answered at {scheduler!r} within {CONNECT_TIMEOUT_S:g} s "
                f"({type(err).__name__}: {err})")) from None
    n = workers or os.cpu_count() or 1
    client = cluster = None
    try:
        with _sigint_deferred(), warnings.catch_warnings():
            # the scheduler's HTTP server moves to a free port when 8787 is taken (another cluster): not news
            warnings.filterwarnings("ignore", message=r"Port \d+ is already in use", category=UserWarning)
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.CRITICAL)
            client = Client(cluster)
            from .plugin import IgnoreSigint

            client.register_plugin(IgnoreSigint())
    except BaseException:  # also the Ctrl-C held during the start: close what was started
        _close(client, cluster)
        raise
    return client, cluster


def _close(client: Any, cluster: Any) -> None:
    """Close the client, then the local cluster (which ends its workers and their planning children)."""
    with _sigint_ignored():  # a second Ctrl-C must not cut the shutdown short
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=10)
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close(timeout=20)


def run_sweep(spec_path: str | Path, db: str | Path = "results.sqlite", workers: int | None = None,
              scheduler: str | None = None, timeout_s: float | None = None, retry_failed: bool = False,
              progress: bool = True, dry_run: bool = False, log: Callable[[str], Any] | None = None,
              on_phase: Callable[[str], Any] | None = None) -> SweepOutcome:
    """Run (or resume) a sweep; returns counts.  Failures of runs are rows, not exceptions.

    Parameters
    ----------
    spec_path : str or Path
        The sweep spec YAML (docs/sweeps.md).
    db : str or Path
        The SQLite results store (created if missing; a dry run creates nothing).
    workers : int, optional
        Worker processes of a local cluster (default: the number of cores).
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:port``) instead of a local cluster.
    timeout_s : float, optional
        Per-run time limit, s (default: the spec's ``timeout_s``).
    retry_failed : bool
        Re-run stored ``error``/``timeout`` rows, replacing them.
    progress : bool
        Show a progress bar on stderr.
    dry_run : bool
        Count runs and tasks, run nothing.
    log : callable, optional
        Receives one-line messages (default: stderr).
    on_phase : callable, optional
        Called with ``"compute"`` once the cluster is up and warm (just before the
        first task is submitted) and ``"done"`` after the last row is committed
        (benchmarks use it to split start-up from compute).

    Returns
    -------
    SweepOutcome

    Raises
    ------
    InputError
        A bad spec, database, address or option (one line naming it).
    KeyboardInterrupt
        Ctrl-C or SIGTERM (:class:`ftastar.errors.Interrupted`); the cluster is
        closed and the sweep is marked ``interrupted`` in the store first.
    """
    def _stderr(s: str) -> None:
        print(s, file=sys.stderr, flush=True)

    say = log or _stderr
    if workers is not None and workers < 1:
        raise InputError("--workers", f"must be >= 1 (got {workers})")
    if workers is not None and scheduler:
        raise InputError("--workers", "give --workers (a local cluster) or --scheduler (an existing one), not both")
    if timeout_s is not None and not (timeout_s > 0 and math.isfinite(timeout_s)):
        raise InputError("--timeout", f"must be > 0 seconds (got {timeout_s})")
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)
    t_start = time.perf_counter()
    spec, text, base = load_spec(spec_path)
    # a dry run creates no file
    check_size(spec, str(spec_path))  # before any file is created
    fresh = not Path(db).exists()
    store = ResultStore(db if (not dry_run or not fresh) else ":memory:", field="--db")
    client: Any = None
    cluster: Any = None
    try:
        try:
            plan = plan_sweep(spec, base, store, timeout_s, retry_failed, str(spec_path), build_tasks=not dry_run)
        except InputError:
            if fresh and not dry_run:  # a spec refused while expanding leaves no empty database behind
                store.close()
                for suffix in ("", "-wal", "-shm"):
                    with contextlib.suppress(OSError):
                        os.unlink(f"{db}{suffix}")
            raise
        replace = store.run_keys(FAILED) if retry_failed else frozenset()
        todo = plan.planned - plan.skipped
        if scheduler and plan.n_tasks and not dry_run:  # an address that answers nothing: one line, no plan line
            client, _ = _connect(scheduler, None)
        where = f"scheduler {scheduler}" if scheduler else f"a local cluster of {workers or os.cpu_count()} worker processes"
        say(f"sweep {spec.name}: {plan.planned} runs ({plan.n_sources} scenarios x {len(plan.runs)} planner runs), "
            f"{plan.skipped} already in {db}, {todo} to do in {plan.n_tasks} tasks on {where}")
        if dry_run or not plan.n_tasks:
            return SweepOutcome(plan.planned, plan.skipped, 0, {}, time.perf_counter() - t_start, 0.0, 0.0,
                                plan.n_tasks, str(db))
        import dask
        import distributed  # noqa: F401  (its config defaults must be loaded before we override some)

        counts = {s: 0 for s in STATUSES}
        new = 0
        outcome = "interrupted"
        bar = None
        t_sub = None
        compute_s = 0.0
        sweep_id: int | None = None
        with _sigterm_interrupts():
            light = dask.config.set(LIGHT_CONFIG) if not scheduler else None
            try:
                sweep_id = store.begin_sweep(spec.name, text, {"workers": workers, "scheduler": scheduler,
                                                               "timeout_s": timeout_s, "retry_failed": retry_failed},
                                             plan.planned, plan.skipped)
                if client is None:
                    client, cluster = _connect(scheduler, workers)
                try:  # planning children up and warm before the clock of the first task starts
                    client.run(warm_runners, None, plan.imports, warm_planners(plan.runs))
                except Exception as err:  # pragma: no cover - the tasks will spawn them anyway
                    say(f"warning: warming the workers failed ({type(err).__name__}: {err})")
                if on_phase:
                    on_phase("compute")
                t_sub = time.perf_counter()
                token = uuid.uuid4().hex[:8]
                futures = {}
                for i, task in enumerate(plan.tasks):
                    fut = client.submit(execute_task, task, key=f"ftastar-sweep-{token}-{i}", pure=False)
                    futures[fut.key] = (fut, task)
                from distributed import KilledWorker, as_completed
                from tqdm import tqdm

                bar = tqdm(total=plan.planned, initial=plan.skipped, desc=spec.name, unit="run", file=sys.stderr,
                           disable=not progress, smoothing=0.05, dynamic_ncols=True, mininterval=0.5)
                for fut in as_completed([f for f, _ in futures.values()]):
                    _, task = futures.pop(fut.key)
                    try:
                        res = fut.result()
                    except KilledWorker as err:
                        res = failed_task(task, f"KilledWorker: the task's worker died {err!s}"[:2000])
                    except Exception as err:
                        from concurrent.futures import CancelledError

                        if isinstance(err, CancelledError):
                            raise RuntimeError("the scheduler cancelled the sweep's tasks (connection lost?)") from err
                        res = failed_task(task, f"{type(err).__name__}: {err}"[:4000])
                    fut.release()
                    new += store.put(res["scenario"], res["rows"], replace_keys=replace)
                    for r in res["rows"]:
                        counts[r["status"]] = counts.get(r["status"], 0) + 1
                    bar.update(len(res["rows"]))
                    bar.set_postfix(found=counts["found"], failed=sum(v for k, v in counts.items() if k != "found"),
                                    refresh=False)
                compute_s = time.perf_counter() - t_sub
                if on_phase:
                    on_phase("done")
                outcome = "completed"
            finally:
                with _sigint_ignored():
                    if bar is not None:
                        bar.close()
                    _close(client, cluster)
                    if light is not None:
                        light.__exit__(None, None, None)
                    if sweep_id is not None:
                        store.end_sweep(sweep_id, new, outcome)
        elapsed = time.perf_counter() - t_start
        return SweepOutcome(plan.planned, plan.skipped, new, {k: v for k, v in counts.items() if v}, elapsed,
                            compute_s, (t_sub or t_start) - t_start, len(plan.tasks), str(db))
    finally:
        if client is not None:  # connected early, then stopped before the sweep began (a no-op after _close)
            with contextlib.suppress(Exception):
                client.close(timeout=10)
        store.close()
