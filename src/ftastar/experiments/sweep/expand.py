"""``ftastar sweep``: many scenarios x planners x parameters x seeds on dask.distributed.

Pieces (docs/sweeps.md has the user's view):

* **Spec** (:class:`SweepSpec`, YAML, unknown keys are errors): scenario sources
  (``file``, ``bundled``, ``scenario`` = file or bundled name, ``generate`` =
  generator parameters where a list is a grid axis, with ``count`` worlds per
  grid point from ``seed0``), planners with ``params`` and a ``grid``, ``seeds``
  for stochastic planners (those taking a ``seed`` parameter), a per-run
  ``timeout_s``, ``imports`` (modules or .py files every worker imports, e.g. to
  register extra planners) and the task granularity.
* **Tasks** carry descriptions only -- a scenario dict or generator parameters
  plus a seed, and the list of (planner, params, seed) runs -- never arrays.  A
  task is, by default, one scenario with all its runs, so the world is built
  (or generated) once and the safety field, cached on the world, is shared by
  every planner of the task.
* **Runner**: a dask worker thread does not plan itself.  It keeps one
  long-lived child process (``python -c ... _runner_main``, spawned, never
  forked) that imports ftastar once, caches the last built world keyed by the
  scenario's source key / content hash and executes one request at a time over a
  pipe.  A request that does not answer within the time limit is ended by
  SIGKILL on the child -- numba loops ignore signals and threads cannot be
  interrupted, a killed process always stops -- the run is recorded as
  ``timeout`` and the next request spawns a fresh child, so the worker stays
  usable.  A child that dies (segfault, OOM kill) gives an ``error`` row.  The
  child dies with its worker (``PR_SET_PDEATHSIG``), so killed workers leave no
  orphans behind.
* **Client** (:func:`run_sweep`): skips run keys already in the store
  (resume), submits the rest, commits every finished task's rows as it
  completes (:mod:`ftastar.experiments.store`), shows a tqdm bar.  Dask
  re-runs tasks whose worker died (``distributed.scheduler.allowed-failures``);
  a task that killed too many workers is recorded as ``error`` rows.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
import os
import pickle
import select
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import traceback
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import InputError
from ..planners.registry import is_builtin, is_stochastic
from .generator import GENERATOR_VERSION, GeneratorParams, params_from_dict, source_key
from .store import FAILED, METRICS, ResultStore, canonical_json, run_key, utcnow

STATUSES = ("found", "no_path", "limit", "failed", "error", "timeout", "infeasible")
STARTUP_TIMEOUT_S = 300.0
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


# =================================================================== the spec
class _S(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SourceEntry(_S):
    """One entry of ``scenarios``: exactly one of the four keys."""

    file: str | None = None
    bundled: str | None = None
    scenario: str | None = None
    generate: dict[str, Any] | None = None

    @model_validator(mode="before")
    @classmethod
    def _str(cls, v):
        return {"scenario": v} if isinstance(v, str) else v

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("file", "bundled", "scenario", "generate") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'file', 'bundled', 'scenario' or 'generate'"
                             + (f" (got {', '.join(given)})" if given else ""))
        return self


class PlannerEntry(_S):
    """One entry of ``planners``: a name, fixed ``params``, a ``grid`` of lists, ``seeds``."""

    name: str = Field(min_length=1)
    params: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    seeds: list[int] | None = None

    @model_validator(mode="before")
    @classmethod
    def _str(cls, v):
        return {"name": v} if isinstance(v, str) else v

    @field_validator("grid")
    @classmethod
    def _grid(cls, v):
        for k, vals in v.items():
            if not vals:
                raise ValueError(f"grid axis {k!r} is empty")
        return v


class SweepSpec(_S):
    name: str = Field(default="sweep", min_length=1)
    description: str = ""
    scenarios: list[SourceEntry] = Field(min_length=1)
    planners: list[PlannerEntry] = Field(min_length=1)
    seeds: list[int] = Field(default_factory=lambda: [0], min_length=1)
    timeout_s: float = Field(default=300.0, gt=0)
    imports: list[str] = Field(default_factory=list)
    tasks: Literal["per-scenario", "per-run"] = "per-scenario"


def _loc(loc) -> str:
    out = ""
    for p in loc:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out


def spec_from_dict(d: Any, where: str = "spec") -> SweepSpec:
    if not isinstance(d, dict):
        raise InputError(where, "a sweep spec must be a YAML mapping")
    try:
        return SweepSpec.model_validate(d)
    except ValidationError as err:
        e = err.errors()[0]
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "missing":
            msg = "required key is missing"
        elif not isinstance(e.get("input"), (dict, list)):
            msg += f" (got {e.get('input')!r})"
        raise InputError(f"{where}: {_loc(e['loc'])}" if e["loc"] else where, msg) from None


def load_spec(path: str | Path) -> tuple[SweepSpec, str, Path]:
    p = Path(path)
    if not p.is_file():
        raise InputError("spec", f"{str(path)!r} is not a file")
    text = p.read_text()
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        raise InputError(f"{p}:{mark.line + 1}" if mark else str(p), f"invalid YAML: {getattr(err, 'problem', err)}") from None
    return spec_from_dict(d, str(p)), text, p.resolve().parent


# =================================================================== expansion
@dataclass(frozen=True)
class RunConfig:
    planner: str
    params: dict
    seed: int

    def as_dict(self) -> dict:
        return {"planner": self.planner, "params": self.params, "seed": self.seed}


@dataclass
class Source:
    """A scenario to run: loaded (``scenario`` dict) or to be generated (``generator`` + ``seed``)."""

    kind: str  # "scenario" | "generate"
    source_key: str
    label: str
    scenario: dict | None = None
    source_path: str | None = None
    scenario_hash: str | None = None
    generator: dict | None = None
    seed: int | None = None
    difficulty: dict = field(default_factory=dict)

    @property
    def generator_version(self) -> int | None:
        return GENERATOR_VERSION if self.kind == "generate" else None

    def payload(self) -> dict:
        return {"kind": self.kind, "source_key": self.source_key, "label": self.label, "scenario": self.scenario,
                "source_path": self.source_path, "generator": self.generator, "seed": self.seed,
                "difficulty": self.difficulty}


def import_extra(entries: list[str]) -> None:
    """Import ``imports`` entries: module names, or paths of .py files (absolute by now)."""
    import importlib
    import importlib.util

    for ent in entries:
        if ent.endswith(".py"):
            name = "ftastar_sweep_import_" + Path(ent).stem
            if name in sys.modules:
                continue
            spec = importlib.util.spec_from_file_location(name, ent)
            if spec is None or not Path(ent).is_file():
                raise InputError("imports", f"{ent!r} is not a Python file")
            mod = importlib.util.module_from_spec(spec)
            sys.modules[name] = mod
            spec.loader.exec_module(mod)
        else:
            try:
                importlib.import_module(ent)
            except ImportError as err:
                raise InputError("imports", f"cannot import {ent!r}: {err}") from None


def resolve_imports(spec: SweepSpec, base: Path) -> list[str]:
    out = []
    for ent in spec.imports:
        if ent.endswith(".py"):
            p = Path(ent)
            out.append(str(p if p.is_absolute() else (base / p).resolve()))
        else:
            out.append(ent)
    return out


_SEQ_FIELDS = {"size", "size_range"}
_DICT_FIELDS = {"shapes", "vehicle"}


def _generate_sources(gen: dict, where: str) -> list[Source]:
    gen = dict(gen)
    count = gen.pop("count", 1)
    seed0 = gen.pop("seed0", 0)
    seeds = gen.pop("seeds", None)
    if not isinstance(count, int) or count < 1:
        raise InputError(f"{where}.count", f"must be an integer >= 1 (got {count!r})")
    if not isinstance(seed0, int) or seed0 < 0:
        raise InputError(f"{where}.seed0", f"must be an integer >= 0 (got {seed0!r})")
    if seeds is not None and (not isinstance(seeds, list) or not all(isinstance(s, int) and s >= 0 for s in seeds)):
        raise InputError(f"{where}.seeds", f"must be a list of integers >= 0 (got {seeds!r})")
    allowed = set(GeneratorParams.model_fields)
    axes, fixed = {}, {}
    for k, v in gen.items():
        if k not in allowed:
            raise InputError(f"{where}.{k}", f"unknown key; allowed: count, seed0, seeds, {', '.join(sorted(allowed))}")
        if k in _SEQ_FIELDS:
            is_axis = isinstance(v, list) and bool(v) and isinstance(v[0], list)
        else:
            is_axis = isinstance(v, list)
        if is_axis:
            if not v:
                raise InputError(f"{where}.{k}", "an empty list gives no worlds")
            axes[k] = v
        else:
            fixed[k] = v
    seed_list = seeds if seeds is not None else list(range(seed0, seed0 + count))
    out = []
    names = list(axes)
    for combo in itertools.product(*[axes[k] for k in names]):
        point = dict(zip(names, combo))
        params = params_from_dict({**fixed, **point}, where)
        canon = params.canonical()
        diff = {"obstacles": None if params.density is not None else params.obstacles, "density": params.density,
                "clutter": params.clutter}
        for k, v in point.items():
            if k not in _DICT_FIELDS:
                diff[k] = v
        for s in seed_list:
            out.append(Source("generate", source_key(params, s), f"generate[{canonical_json(point)}] seed {s}",
                              generator=canon, seed=int(s), difficulty=dict(diff)))
    return out


def expand_sources(spec: SweepSpec, base: Path, where: str = "spec") -> list[Source]:
    from ..world.scenario import load_scenario

    out: list[Source] = []
    for i, ent in enumerate(spec.scenarios):
        loc = f"{where}: scenarios[{i}]"
        if ent.generate is not None:
            out.extend(_generate_sources(ent.generate, f"{loc}.generate"))
            continue
        if ent.file is not None:
            p = Path(ent.file)
            p = p if p.is_absolute() else base / p
            if not p.is_file():
                raise InputError(f"{loc}.file", f"{ent.file!r} is not a file")
            target = str(p)
        elif ent.bundled is not None:
            from ..world.scenario import bundled_dir, bundled_names

            if ent.bundled not in bundled_names():
                raise InputError(f"{loc}.bundled", f"unknown bundled scenario {ent.bundled!r}; bundled: {', '.join(bundled_names())}")
            target = str(bundled_dir() / f"{ent.bundled}.yaml")
        else:
            p = Path(ent.scenario)
            target = str(base / p) if not p.is_absolute() and (base / p).is_file() else ent.scenario
        try:
            sc = load_scenario(target)
        except InputError as err:
            raise InputError(f"{loc} ({err.field})", err.problem) from None
        h = sc.content_hash()
        out.append(Source("scenario", f"scenario:{h}", sc.name, scenario=sc.model_dump(mode="json"),
                          source_path=sc.source_path, scenario_hash=h,
                          difficulty={"n_obstacles": len(sc.world.obstacles)}))
    seen, uniq = set(), []
    for s in out:  # the same world listed twice runs once
        if s.source_key not in seen:
            seen.add(s.source_key)
            uniq.append(s)
    return uniq


def expand_runs(spec: SweepSpec, where: str = "spec", validate: bool = True) -> list[RunConfig]:
    from ..planners import make_planner

    out: list[RunConfig] = []
    for i, ent in enumerate(spec.planners):
        names = list(ent.grid)
        seeds = ent.seeds if ent.seeds is not None else (spec.seeds if is_stochastic(ent.name) else [0])
        for combo in itertools.product(*[ent.grid[k] for k in names]):
            params = {**ent.params, **dict(zip(names, combo))}
            try:
                canonical_json(params)
            except (TypeError, ValueError):
                raise InputError(f"{where}: planners[{i}]", f"parameters must be plain YAML values (got {params!r})") from None
            if validate:
                try:
                    make_planner(ent.name, **params)
                except InputError as err:
                    raise InputError(f"{where}: planners[{i}] ({err.field})", err.problem) from None
            for s in seeds:
                out.append(RunConfig(ent.name, params, int(s)))
    uniq = list(dict.fromkeys(out_key(r) for r in out))
    by = {out_key(r): r for r in out}
    return [by[k] for k in uniq]


def out_key(r: RunConfig) -> str:
    return canonical_json([r.planner, r.params, r.seed])


@dataclass
class Plan:
    spec: SweepSpec
    sources: list[Source]
    runs: list[RunConfig]
    tasks: list[dict]
    planned: int
    skipped: int
    imports: list[str]


def plan_sweep(spec: SweepSpec, base: Path, store: ResultStore, timeout_s: float | None = None,
               retry_failed: bool = False, where: str = "spec") -> Plan:
    """Expand a spec against a store: which runs remain, grouped into tasks."""
    imports = resolve_imports(spec, base)
    import_extra(imports)
    sources = expand_sources(spec, base, where)
    runs = expand_runs(spec, where)
    limit = float(timeout_s if timeout_s is not None else spec.timeout_s)
    done = store.run_keys()
    if retry_failed:
        done -= store.run_keys(FAILED)
    tasks: list[dict] = []
    planned = len(sources) * len(runs)
    skipped = 0
    for src in sources:
        h = src.scenario_hash
        if h is None:
            known = store.scenario_for_source(src.source_key)
            # not generated yet, or only failed so far: rows then carry the stand-in identity
            h = known["scenario_hash"] if known else standin_hash(src.source_key)
        todo = [r for r in runs if run_key(h, r.planner, r.params, r.seed, src.generator_version) not in done]
        skipped += len(runs) - len(todo)
        if not todo:
            continue
        groups = [todo] if spec.tasks == "per-scenario" else [[r] for r in todo]
        for g in groups:
            tasks.append({"source": src.payload(), "runs": [r.as_dict() for r in g], "timeout_s": limit,
                          "imports": imports, "sweep": spec.name})
    return Plan(spec, sources, runs, tasks, planned, skipped, imports)


# =================================================================== the runner child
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
    from ..pipeline import prepare
    from ..world.grid import VoxelGrid
    from ..world.scenario import scenario_from_dict
    from .generator import generate, scenario_yaml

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
    from ..pipeline import jsonable, run

    info = _child_prepare(msg["source"])
    setup = _CHILD_CACHE["setup"]
    if setup is None:
        return {"status": "infeasible", "error": info["reason"]}
    problem = dataclasses.replace(setup.problem, seed=int(msg["seed"]))
    s2 = dataclasses.replace(setup, problem=problem)
    t0 = time.perf_counter()
    c0 = time.process_time()
    result, metrics = run(s2, msg["planner"], dict(msg["params"]))
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    stats = {k: v for k, v in result.stats.items() if not str(k).startswith("_")}
    return jsonable({"status": result.status, "found": result.found, "message": result.message,
                     "metrics": metrics, "expanded_nodes": result.expanded_nodes,
                     "search_time_s": result.search_time_s, "total_time_s": result.total_time_s,
                     "run_wall_s": wall, "run_cpu_s": cpu, "stats": stats})


def _set_pdeathsig() -> None:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:  # pragma: no cover - non-Linux
        pass


def _runner_main() -> None:
    """Entry point of the runner child (``python -c ...; _runner_main()`` PARENT_PID)."""
    parent = int(sys.argv[1]) if len(sys.argv) > 1 else None
    _set_pdeathsig()
    if parent is not None and os.getppid() != parent:
        os._exit(0)  # the parent died before we could register the death signal
    proto_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed by planners goes to stderr, not into the protocol
    sys.stdout = sys.stderr
    proto_in = sys.stdin.buffer
    from ..pipeline import prepare  # noqa: F401  (warm imports before "ready")
    from ..planners import planner_names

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

    def __init__(self):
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
        cmd = [sys.executable, "-c", "from ftastar.experiments.sweep import _runner_main; _runner_main()",
               str(os.getpid())]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, bufsize=0,
                                     close_fds=True)
        self.generation += 1
        st, reply = self._recv(STARTUP_TIMEOUT_S)
        if st != "ok":
            self.kill()
            raise RuntimeError(f"runner child failed to start ({st}: {reply})")
        self.spawn_s += time.perf_counter() - t0

    def kill(self) -> None:
        if self.proc is not None:
            try:
                self.proc.kill()
            except ProcessLookupError:  # pragma: no cover
                pass
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:  # pragma: no cover
                pass
            for f in (self.proc.stdin, self.proc.stdout):
                try:
                    f.close()
                except Exception:  # pragma: no cover
                    pass
        self.proc = None

    def _recv(self, timeout: float):
        fd = self.proc.stdout.fileno()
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
                code = self.proc.wait()
                return "died", f"the planning process died (exit code {code}" + (
                    f", signal {signal.Signals(-code).name})" if code < 0 else ")")
            buf += chunk
            if not have_head and len(buf) >= 8:
                need = struct.unpack("!Q", buf[:8])[0]
                buf = buf[8:]
                have_head = True
            if have_head and len(buf) >= need:
                return "ok", pickle.loads(buf[:need])

    def request(self, msg: dict, timeout: float):
        """Send one request; returns ("ok", reply), ("timeout", None) or ("died", text)."""
        if not self.alive():
            self._spawn()
        try:
            _write_msg(self.proc.stdin, msg)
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


class _checkout:
    """Borrow an idle runner of this process (one per concurrently running task)."""

    def __enter__(self) -> Runner:
        with _POOL_LOCK:
            if _FREE:
                self.r = _FREE.pop()
            else:
                self.r = Runner()
                if not _ALL:
                    import atexit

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
                import atexit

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
        if r.alive():
            pids.append(r.proc.pid)
    return pids


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return f"{get_worker().address} pid {os.getpid()}"
    except Exception:
        return f"local pid {os.getpid()}"


def _row(task: dict, info: dict, run: dict, out: dict, limit: float) -> dict:
    from .. import __version__

    src = task["source"]
    gv = GENERATOR_VERSION if src["kind"] == "generate" else None
    h = info.get("scenario_hash")
    metrics = out.get("metrics") or {}
    diff = info.get("difficulty") or src.get("difficulty") or {}
    row = {
        "run_key": run_key(h, run["planner"], run["params"], run["seed"], gv),
        "sweep": task.get("sweep"), "scenario_hash": h, "scenario_name": info.get("scenario_name"),
        "source_key": src["source_key"], "generator_version": gv, "planner": run["planner"],
        "params": canonical_json(run["params"]), "seed": int(run["seed"]),
        "status": out["status"], "found": bool(out.get("found", False)), "message": out.get("message"),
        "error": out.get("error"),
        **{m: metrics.get(m) for m in METRICS},
        "expanded_nodes": out.get("expanded_nodes"), "search_time_s": out.get("search_time_s"),
        "total_time_s": out.get("total_time_s"), "run_wall_s": out.get("run_wall_s"),
        "run_cpu_s": out.get("run_cpu_s"),
        "world_time_s": info.get("world_time_s"), "time_limit_s": limit,
        "n_obstacles": diff.get("n_obstacles"), "density": diff.get("density"), "clutter": diff.get("clutter"),
        "occupied_fraction": diff.get("occupied_fraction"), "difficulty": diff,
        "metrics": metrics or None, "stats": out.get("stats"),
        "software_version": __version__, "worker": _worker_name(), "host": socket.gethostname(),
        "finished_at": utcnow(),
    }
    return row


def _scenario_row(task: dict, info: dict) -> dict:
    src = task["source"]
    diff = info.get("difficulty") or {}
    return {"scenario_hash": info["scenario_hash"], "source_key": src["source_key"], "name": info.get("scenario_name"),
            "yaml": info.get("yaml"), "generator_version": GENERATOR_VERSION if src["kind"] == "generate" else None,
            "feasible": None if info.get("feasible") is None else int(bool(info["feasible"])),
            "n_obstacles": diff.get("n_obstacles"), "occupied_fraction": diff.get("occupied_fraction"),
            "difficulty": canonical_json(diff)}


def _fmt_limit(x: float) -> str:
    return f"{x:g} s"


def execute_task(task: dict) -> dict:
    """Run one task (on a dask worker, or anywhere): returns the scenario row and one row per run."""
    with _checkout() as runner:
        return _execute(task, runner)


def _execute(task: dict, runner: Runner) -> dict:
    limit = float(task["timeout_s"])
    src = task["source"]
    base = {"imports": task.get("imports", []), "source": src}
    rows: list[dict] = []

    def prepare_world():
        st, reply = runner.request({**base, "op": "prepare"}, limit)
        if st == "ok" and reply["ok"]:
            return "ok", reply["value"]
        if st == "timeout":
            return "timeout", f"building the world exceeded the time limit of {_fmt_limit(limit)}"
        if st == "died":
            return "error", reply
        return "error", reply["error"] + "\n" + reply.get("traceback", "")

    st, info = prepare_world()
    gen_seen = runner.generation
    if st != "ok":
        info_fail = _fallback_info(src)
        for run in task["runs"]:
            rows.append(_row(task, info_fail, run, {"status": st, "error": info}, limit))
        return {"scenario": _scenario_row(task, info_fail) if info_fail.get("yaml") is not None else None, "rows": rows}
    for run in task["runs"]:
        if info.get("feasible") is False:
            rows.append(_row(task, info, run, {"status": "infeasible", "error": info.get("reason")}, limit))
            continue
        if runner.generation != gen_seen or not runner.alive():
            # the child was replaced after a timeout: rebuild the world outside the next run's limit
            pst, pinfo = prepare_world()
            gen_seen = runner.generation
            if pst != "ok":
                rows.append(_row(task, info, run, {"status": pst, "error": pinfo}, limit))
                continue
        t0 = time.perf_counter()
        st, reply = runner.request({**base, "op": "run", **run}, limit)
        if st == "ok" and reply["ok"]:
            out = reply["value"]
        elif st == "ok":
            out = {"status": "error", "error": reply["error"] + "\n" + reply.get("traceback", "")}
        elif st == "timeout":
            out = {"status": "timeout", "error": f"exceeded the time limit of {_fmt_limit(limit)}; planning process killed",
                   "run_wall_s": time.perf_counter() - t0}
        else:
            out = {"status": "error", "error": reply, "run_wall_s": time.perf_counter() - t0}
        rows.append(_row(task, info, run, out, limit))
    return {"scenario": _scenario_row(task, info), "rows": rows}


def standin_hash(source_key: str) -> str:
    """Identity of a generated world whose content hash is unknown because generating it failed."""
    return f"unbuilt:{source_key}"


def _fallback_info(src: dict) -> dict:
    """Scenario identity when the world could not be built (timeout, crash, lost worker).

    A file scenario's content hash is cheap (no world needed).  A generated world's
    is not -- generating it is what failed -- so its rows get the stand-in identity
    :func:`standin_hash`; once the world is built on a later ``--retry-failed`` the
    store replaces those rows (:meth:`ResultStore.put`).
    """
    try:
        if src["kind"] == "generate":
            return {"scenario_hash": standin_hash(src["source_key"]), "scenario_name": src.get("label"),
                    "feasible": None, "difficulty": dict(src.get("difficulty") or {}), "yaml": None}
        from ..world.scenario import scenario_from_dict
        from .generator import scenario_yaml

        sc = scenario_from_dict(src["scenario"], src.get("source_path"))
        return {"scenario_hash": sc.content_hash(), "scenario_name": sc.name, "feasible": None,
                "difficulty": dict(src.get("difficulty") or {}), "yaml": scenario_yaml(sc)}
    except Exception as err:  # pragma: no cover - defensive
        return {"scenario_hash": f"unknown:{src['source_key']}", "scenario_name": src.get("label"),
                "difficulty": dict(src.get("difficulty") or {}), "reason": str(err)}


# =================================================================== the client
@dataclass
class SweepOutcome:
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


def _connect(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="60s"), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_sweep(spec_path: str | Path, db: str | Path = "results.sqlite", workers: int | None = None,
              scheduler: str | None = None, timeout_s: float | None = None, retry_failed: bool = False,
              progress: bool = True, dry_run: bool = False, log=None, on_phase=None) -> SweepOutcome:
    """Run (or resume) a sweep; returns counts.  Failures of runs are rows, not exceptions.

    ``on_phase(name)``, if given, is called with ``"compute"`` once the cluster is up
    and warm (just before the first task is submitted) and ``"done"`` after the last
    row is committed (benchmarks use it to split start-up from compute).
    """
    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    if workers is not None and workers < 1:
        raise InputError("--workers", f"must be >= 1 (got {workers})")
    if workers is not None and scheduler:
        raise InputError("--workers", "give --workers (a local cluster) or --scheduler (an existing one), not both")
    if timeout_s is not None and not (timeout_s > 0 and math.isfinite(timeout_s)):
        raise InputError("--timeout", f"must be > 0 seconds (got {timeout_s})")
    t_start = time.perf_counter()
    spec, text, base = load_spec(spec_path)
    store = ResultStore(db if (not dry_run or Path(db).exists()) else ":memory:")  # a dry run creates no file
    try:
        plan = plan_sweep(spec, base, store, timeout_s, retry_failed, str(spec_path))
        replace = store.run_keys(FAILED) if retry_failed else frozenset()
        todo = plan.planned - plan.skipped
        where = f"scheduler {scheduler}" if scheduler else f"a local cluster of {workers or os.cpu_count()} worker processes"
        log(f"sweep {spec.name}: {plan.planned} runs ({len(plan.sources)} scenarios x {len(plan.runs)} planner runs), "
            f"{plan.skipped} already in {db}, {todo} to do in {len(plan.tasks)} tasks on {where}")
        if dry_run or not plan.tasks:
            return SweepOutcome(plan.planned, plan.skipped, 0, {}, time.perf_counter() - t_start, 0.0, 0.0,
                                len(plan.tasks), str(db))
        sweep_id = store.begin_sweep(spec.name, text, {"workers": workers, "scheduler": scheduler,
                                                       "timeout_s": timeout_s, "retry_failed": retry_failed},
                                     plan.planned, plan.skipped)
        counts = {s: 0 for s in STATUSES}
        new = 0
        outcome = "interrupted"
        client = cluster = None
        bar = None
        t_sub = None
        compute_s = 0.0
        import dask
        import distributed  # noqa: F401  (its config defaults must be loaded before we override some)

        light = dask.config.set(LIGHT_CONFIG) if not scheduler else None
        try:
            client, cluster = _connect(scheduler, workers)
            try:  # planning children up and warm before the clock of the first task starts
                client.run(warm_runners, None, plan.imports, warm_planners(plan.runs))
            except Exception as err:  # pragma: no cover - the tasks will spawn them anyway
                log(f"warning: warming the workers failed ({type(err).__name__}: {err})")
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
                    res = _failed_task(task, f"KilledWorker: the task's worker died {err!s}"[:2000])
                except Exception as err:
                    from concurrent.futures import CancelledError

                    if isinstance(err, CancelledError):
                        raise RuntimeError("the scheduler cancelled the sweep's tasks (connection lost?)") from err
                    res = _failed_task(task, f"{type(err).__name__}: {err}"[:4000])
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
            if bar is not None:
                bar.close()
            if client is not None:
                try:
                    client.close(timeout=10)
                except Exception:  # pragma: no cover
                    pass
            if cluster is not None:
                try:
                    cluster.close(timeout=20)
                except Exception:  # pragma: no cover
                    pass
            if light is not None:
                light.__exit__(None, None, None)
            store.end_sweep(sweep_id, new, outcome)
        elapsed = time.perf_counter() - t_start
        return SweepOutcome(plan.planned, plan.skipped, new, {k: v for k, v in counts.items() if v}, elapsed,
                            compute_s, (t_sub or t_start) - t_start, len(plan.tasks), str(db))
    finally:
        store.close()


def _failed_task(task: dict, text: str) -> dict:
    info = _fallback_info(task["source"])
    rows = [_row(task, info, run, {"status": "error", "error": text}, float(task["timeout_s"])) for run in task["runs"]]
    return {"scenario": _scenario_row(task, info) if info.get("yaml") is not None else None, "rows": rows}
