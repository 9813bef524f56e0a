"""The planning child processes of a sweep worker: spawn, warm-up, one request at a time, deadlines, kill.

A dask worker thread does not plan itself.  It keeps one long-lived child
process (``python -c "...; runner_main()"``, spawned, never forked) that
imports ftastar once, caches the last built world keyed by the scenario's
source key and executes one request at a time over a pipe.  A request that does
not answer within the time limit is ended by SIGKILL on the child -- numba loops
ignore signals and threads cannot be interrupted, a killed process always
stops -- and the next request spawns a fresh child, so the worker stays usable.
A child that dies (segfault, OOM kill) is reported as such.  The child dies with
its worker (``PR_SET_PDEATHSIG``), so killed workers leave no orphans, and it
ignores SIGINT: a Ctrl-C in the terminal reaches the whole process group, and
the child is stopped by its parent, never by the keyboard (no tracebacks).
"""

from __future__ import annotations

import atexit
import contextlib
import dataclasses
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import time
import traceback
from typing import Any

from ...errors import InputError
from ...planners.registry import is_builtin
from ..generator import params_from_dict
from .expand import RunConfig
from .spec import import_extra

STARTUP_TIMEOUT_S = 300.0
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
#: the command line of a planning child (the parent's pid is appended)
CHILD_COMMAND = (sys.executable, "-c", "from ftastar.experiments.sweep.runner import runner_main; runner_main()")


def _write_msg(f, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    f.write(struct.pack("!Q", len(data)) + data)
    f.flush()


def _read_exact_blocking(f, n: int) -> bytes | None:
    buf = b""
    while len(buf) < n:
        chunk = f.read(n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return buf


_CHILD_CACHE: dict = {"key": None}
_CHILD_IMPORTED: set = set()


def _child_prepare(source: dict) -> dict:
    """Build (or generate) the world of a task; cached: the last one, keyed by source key."""
    from ...pipeline import prepare
    from ...world.grid import VoxelGrid
    from ...world.scenario import scenario_from_dict
    from ..generator import generate, scenario_yaml

    key = source["source_key"]
    if _CHILD_CACHE.get("key") == key:
        return {**_CHILD_CACHE["info"], "cached": True}
    _CHILD_CACHE.clear()
    t0 = time.perf_counter()
    setup = None
    reason = None
    meta = None
    if source["kind"] == "generate":
        g = generate(params_from_dict(source["generator"]), source["seed"])
        sc, meta, setup = g.scenario, g.meta, g.setup
        feasible = meta["feasible"]
        reason = meta.get("reason")
        if feasible is False:
            setup = None
    else:
        sc = scenario_from_dict(source["scenario"], source.get("source_path"))
        feasible = None
    if setup is None and feasible is not False:
        try:
            setup = prepare(sc)
        except InputError as err:
            feasible, reason = False, str(err)
    if setup is not None and feasible is None:
        feasible = True
    diff = dict(source.get("difficulty") or {})
    diff["n_obstacles"] = len(sc.world.obstacles)
    occ = None
    if setup is not None:
        import numpy as np

        occ = round(float(np.mean(VoxelGrid.interior(setup.world.blocked_raw))), 5)
    elif meta is not None:
        occ = meta.get("occupied_fraction")
    diff["occupied_fraction"] = occ
    info = {"scenario_hash": sc.content_hash(), "scenario_name": sc.name, "feasible": feasible, "reason": reason,
            "difficulty": diff, "yaml": scenario_yaml(sc), "world_time_s": time.perf_counter() - t0, "cached": False}
    _CHILD_CACHE.update(key=key, info=info, setup=setup)
    return info


def _child_run(msg: dict) -> dict:
    from ...formatting import jsonable
    from ...pipeline import run

    info = _child_prepare(msg["source"])
    setup = _CHILD_CACHE["setup"]
    if setup is None:
        return {"status": "infeasible", "error": info["reason"]}
    if msg.get("flight"):
        return _child_fly(msg, setup.scenario)
    problem = dataclasses.replace(setup.problem, seed=int(msg["seed"]))
    s2 = dataclasses.replace(setup, problem=problem)
    t0 = time.perf_counter()
    c0 = time.process_time()
    result, metrics = run(s2, msg["planner"], dict(msg["params"]))
    if "travel_feasible" in result.stats:  # whether the path can be flown in the current (store.TRAVEL_COLUMNS)
        metrics["travel_feasible"] = bool(result.stats["travel_feasible"])
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    stats = {k: v for k, v in result.stats.items() if not str(k).startswith("_")}
    return jsonable({"status": result.status, "found": result.found, "message": result.message,
                     "metrics": metrics, "expanded_nodes": result.expanded_nodes,
                     "search_time_s": result.search_time_s, "total_time_s": result.total_time_s,
                     "run_wall_s": wall, "run_cpu_s": cpu, "stats": stats})


#: what a flight run (``flight: blind | replan``) stores in ``metrics``
FLIGHT_METRICS = ("reached_goal", "collided", "replans", "min_clearance_flown_m", "distance_flown_m", "time_to_goal_s",
                  "pings", "sensed_voxels", "map_update_time_s")


def _child_fly(msg: dict, scenario) -> dict:
    """Plan and fly one run against the scenario's truth (the world is rebuilt: the loop updates it)."""
    import numpy as np

    from ...autonomy import ReplanSettings, fly_with_replanning
    from ...autonomy.loop import REASON_BACKED_OFF
    from ...formatting import jsonable
    from ...pipeline import prepare
    from ...world.truth import build_truth_world, map_errors, prior_raw_world

    t0 = time.perf_counter()
    c0 = time.process_time()
    setup = prepare(scenario, seed=int(msg["seed"]))
    truth = build_truth_world(scenario)
    if truth is None:  # the prior is right
        truth = prior_raw_world(scenario)
    flight = fly_with_replanning(setup, truth, ReplanSettings(replan=msg["flight"] == "replan", planner=msg["planner"],
                                                              params=dict(msg["params"]) or None, seed=int(msg["seed"])))
    d = flight.to_dict()
    metrics = {k: d[k] for k in FLIGHT_METRICS}
    rt = d["replan_time_s"]
    metrics.update(replan_time_p50_s=rt["p50"], replan_time_p95_s=rt["p95"], replan_time_max_s=rt["max"],
                   replan_times_s=[float(x) for x in flight.replan_times_s()], reason=d["reason"], flight=msg["flight"])
    refuted = [int(r["index"]) for r in flight.refuted]
    metrics.update(back_offs=sum(e.reason == REASON_BACKED_OFF for e in flight.events), refuted=len(refuted))
    if scenario.truth is not None:
        errors = map_errors(scenario)
        metrics["map_errors"] = {k: v for k, v in errors.items() if k.startswith("n_")}
        # a refuted prior obstacle that the chart had right would be a false refutation (the dangerous kind)
        wrong = {int(e["prior_index"]) for e in errors["shifted"] + errors["scaled"]} | \
            {int(e["index"]) for e in errors["phantom"]}
        metrics["refuted_correct"] = sum(k not in wrong for k in refuted)
    plan = flight.prior_plan
    if plan.found:
        metrics["length_m"] = float(np.sum(np.linalg.norm(np.diff(plan.samples, axis=0), axis=1)))
    return jsonable({"status": plan.status, "found": bool(flight.reached_goal), "message": d["reason"],
                     "metrics": metrics, "expanded_nodes": plan.expanded_nodes, "search_time_s": plan.search_time_s,
                     "total_time_s": plan.total_time_s, "run_wall_s": time.perf_counter() - t0,
                     "run_cpu_s": time.process_time() - c0, "stats": {}})


def _set_pdeathsig() -> None:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:  # pragma: no cover - non-Linux
        pass


def runner_main() -> None:
    """Entry point of a planning child (:data:`CHILD_COMMAND` + the parent's pid)."""
    parent = int(sys.argv[1]) if len(sys.argv) > 1 else None
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops us, not the terminal's Ctrl-C
    _set_pdeathsig()
    if parent is not None and os.getppid() != parent:
        os._exit(0)  # the parent died before we could register the death signal
    proto_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed by planners goes to stderr, not into the protocol
    sys.stdout = sys.stderr
    proto_in = sys.stdin.buffer
    from ...pipeline import prepare  # noqa: F401  (warm imports before "ready")
    from ...planners import planner_names

    planner_names()
    _write_msg(proto_out, {"ready": True, "pid": os.getpid()})
    while True:
        head = _read_exact_blocking(proto_in, 8)
        if head is None:
            os._exit(0)
        body = _read_exact_blocking(proto_in, struct.unpack("!Q", head)[0])
        if body is None:
            os._exit(0)
        msg = pickle.loads(body)
        try:
            new = [m for m in msg.get("imports", []) if m not in _CHILD_IMPORTED]
            if new:
                import_extra(new)
                _CHILD_IMPORTED.update(new)
            if msg["op"] == "prepare":
                reply = {"ok": True, "value": _child_prepare(msg["source"])}
            elif msg["op"] == "run":
                reply = {"ok": True, "value": _child_run(msg)}
            elif msg["op"] == "sleep":  # for tests of the machinery
                time.sleep(float(msg["seconds"]))
                reply = {"ok": True, "value": None}
            else:
                reply = {"ok": True, "value": {"pid": os.getpid()}}
        except Exception as err:
            tb = traceback.format_exc(limit=6)
            reply = {"ok": False, "error": f"{type(err).__name__}: {err}", "traceback": tb[-4000:]}
        _write_msg(proto_out, reply)


class Runner:
    """A long-lived planning child process with per-request deadlines (one per worker thread)."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self.generation = 0
        self.spawn_s = 0.0

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def _spawn(self) -> None:
        env = dict(os.environ)
        for v in _THREAD_VARS:
            env.setdefault(v, "1")
        t0 = time.perf_counter()
        cmd = [*CHILD_COMMAND, str(os.getpid())]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, bufsize=0,
                                     close_fds=True)
        self.generation += 1
        st, reply = self._recv(STARTUP_TIMEOUT_S)
        if st != "ok":
            self.kill()
            raise RuntimeError(f"runner child failed to start ({st}: {reply})")
        self.spawn_s += time.perf_counter() - t0

    def kill(self) -> None:
        """End the child (SIGKILL) and reap it; the next request spawns a new one."""
        if self.proc is not None:
            with contextlib.suppress(ProcessLookupError):
                self.proc.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.proc.wait(timeout=30)
            for f in (self.proc.stdin, self.proc.stdout):
                if f is not None:
                    with contextlib.suppress(Exception):
                        f.close()
        self.proc = None

    def _child(self) -> subprocess.Popen:
        assert self.proc is not None and self.proc.stdin is not None and self.proc.stdout is not None, "no child"
        return self.proc

    def _recv(self, timeout: float) -> tuple[str, Any]:
        proc = self._child()
        assert proc.stdout is not None
        fd = proc.stdout.fileno()
        deadline = time.monotonic() + timeout
        buf = b""
        need = 8
        have_head = False
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return "timeout", None
            r, _, _ = select.select([fd], [], [], remaining)
            if not r:
                return "timeout", None
            chunk = os.read(fd, need - len(buf))
            if not chunk:
                code = proc.wait()
                return "died", f"the planning process died (exit code {code}" + (
                    f", signal {signal.Signals(-code).name})" if code < 0 else ")")
            buf += chunk
            if not have_head and len(buf) >= 8:
                need = struct.unpack("!Q", buf[:8])[0]
                buf = buf[8:]
                have_head = True
            if have_head and len(buf) >= need:
                return "ok", pickle.loads(buf[:need])

    def request(self, msg: dict, timeout: float) -> tuple[str, Any]:
        """Send one request; returns ("ok", reply), ("timeout", None) or ("died", text)."""
        if not self.alive():
            self._spawn()
        stdin = self._child().stdin
        assert stdin is not None
        try:
            _write_msg(stdin, msg)
        except (BrokenPipeError, OSError):
            self.kill()
            return "died", "the planning process died before the request"
        st, reply = self._recv(timeout)
        if st != "ok":
            self.kill()  # a timed-out child is killed; a dead one reaped; the next request respawns
        return st, reply


_POOL_LOCK = threading.Lock()
_FREE: list[Runner] = []  # idle runners of this worker process
_ALL: list[Runner] = []


class checkout:
    """Borrow an idle runner of this process (one per concurrently running task)."""

    def __enter__(self) -> Runner:
        with _POOL_LOCK:
            if _FREE:
                self.r = _FREE.pop()
            else:
                self.r = Runner()
                if not _ALL:
                    atexit.register(_kill_all)
                _ALL.append(self.r)
        return self.r

    def __exit__(self, *exc):
        with _POOL_LOCK:
            _FREE.append(self.r)
        return False


def _kill_all() -> None:
    for r in list(_ALL):
        r.kill()


_WARM_SCENARIO = {"name": "warm-up", "world": {"size": [40, 30, 24], "obstacles": [
    {"type": "sphere", "center": [20, 15, 12], "radius": 4}]}, "start": [6, 15, 12], "goal": [34, 15, 12]}


def warm_planners(runs: list[RunConfig]) -> list[tuple[str, dict]]:
    """The built-in planners of a sweep with their first parameter set (what ``warm_runners`` exercises)."""
    out, seen = [], set()
    for r in runs:
        if r.planner in seen or r.planner.startswith("ompl:") or not is_builtin(r.planner):
            continue  # never warm up unknown (e.g. test-only) planners
        seen.add(r.planner)
        out.append((r.planner, dict(r.params)))
    return out


def warm_runners(n: int | None = None, imports: list[str] | None = None,
                 planners: list | None = None) -> list[int]:
    """Start and warm up this worker's planning children before the first task (``client.run``).

    Spawning (imports) and loading the numba caches then happen during the
    sweep's start-up instead of inside the first runs' timings: every built-in
    planner of the sweep (``planners``: (name, params) pairs) plans a tiny world
    once.  Returns the children's pids.
    """
    if n is None:
        try:
            from distributed import get_worker

            n = int(get_worker().state.nthreads)
        except Exception:
            n = 1
    with _POOL_LOCK:
        while len(_FREE) < n:
            r = Runner()
            if not _ALL:
                atexit.register(_kill_all)
            _ALL.append(r)
            _FREE.append(r)
        runners = list(_FREE[:n])
    pids = []
    src = {"kind": "scenario", "source_key": "warm-up", "scenario": _WARM_SCENARIO, "source_path": None,
           "difficulty": {}}
    for r in runners:
        for name, params in planners or [("astar", {})]:
            _st, _ = r.request({"op": "run", "source": src, "planner": name, "params": params, "seed": 0,
                               "imports": imports or []}, 60.0)
        if r.proc is not None and r.alive():
            pids.append(r.proc.pid)
    return pids


