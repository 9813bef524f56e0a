"""Generator, sweep spec, results store and the fault tolerance of ``ftastar sweep``.

The fault tests use real processes only: the sweep CLI run as a subprocess
(``python -m ftastar.cli.main``), killed with SIGKILL; a real
``dask scheduler`` and ``dask worker`` pair on 127.0.0.1, one worker killed;
test-only planners (``tests/sweep_test_planners.py``, loaded by the spec's
``imports:``) that spin in numba code, raise or segfault.
"""

import contextlib
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from contract import default_signals

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
TEST_PLANNERS = str(HERE / "sweep_test_planners.py")


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "ftastar.cli.main", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def spawn(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "ftastar.cli.main", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_signals, **kw)


def kill_group(p):
    """End a process we started and everything in its session (cluster processes it spawned)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(p.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        p.wait(timeout=30)


def write(path, obj):
    path.write_text(yaml.safe_dump(obj, sort_keys=False))
    return path


def small_world(tmp_path, name="small", start=(10, 10, 15)):
    return write(tmp_path / f"{name}.yaml", {
        "name": name, "world": {"size": [60, 50, 30], "resolution": 1.0,
                                "obstacles": [{"type": "box", "min": [25, 0, 0], "max": [30, 30, 30]}]},
        "start": list(start), "goal": [50, 12, 15]})


def rows(db, order="run_key"):
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    out = [dict(r) for r in con.execute(f"SELECT * FROM runs ORDER BY {order}")]
    con.close()
    return out


def count_rows(db) -> int:
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return int(con.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def wait_rows(db, n, proc, timeout=120):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if count_rows(db) >= n:
            return count_rows(db)
        if proc.poll() is not None:
            _out, err = proc.communicate()
            raise AssertionError(f"sweep ended early (rc {proc.returncode}): {err[-2000:]}")
        time.sleep(0.1)
    raise AssertionError(f"no {n} rows after {timeout} s")


def integrity(db) -> str:
    con = sqlite3.connect(db)
    try:
        return con.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        con.close()


# ------------------------------------------------------------------ generator
def test_generator_is_reproducible_feasible_and_flags_infeasible():
    from ftastar.experiments.generator import GeneratorParams, generate, generate_scenario, generator_metadata, scenario_yaml
    from ftastar.pipeline import prepare, run
    from ftastar.world.scenario import scenario_from_dict

    p = GeneratorParams(obstacles=12, clutter=0.5, shapes={"sphere": 1, "box": 2, "cylinder": 1, "ellipsoid": 1})
    a, b = scenario_yaml(generate_scenario(p, 7)), scenario_yaml(generate_scenario(p.model_dump(), 7))
    assert a == b
    assert a != scenario_yaml(generate_scenario(p, 8))
    sc = scenario_from_dict(yaml.safe_load(a))
    meta = generator_metadata(sc)
    assert meta["feasible"] is True and meta["n_obstacles"] == 12 and meta["seed"] == 7
    assert {o.type for o in sc.world.obstacles} <= {"sphere", "box", "cylinder", "ellipsoid"}
    res, _ = run(prepare(sc), "astar")
    assert res.found and abs(res.length_m - meta["astar_length_m"]) < 1e-2
    # endpoints may be swallowed when the endpoint clearance is switched off: flagged, not hidden
    g = generate({"size": [60, 60, 40], "obstacles": 300, "size_range": [5, 9], "endpoint_margin_m": 5,
                  "endpoint_clearance_m": 0.0, "max_tries": 2}, 0)
    assert g.meta["feasible"] is False and g.meta["attempt"] == 1 and "start" in g.meta["reason"]
    assert generator_metadata(g.scenario)["feasible"] is False
    # density drives the obstacle count
    d = generate({"density": 0.2, "check": "none"}, 1)
    assert d.meta["obstacle_volume_fraction"] >= 0.2 and d.setup is None


@pytest.mark.slow
def test_generate_cli_writes_a_file_plan_accepts(tmp_path):
    out = tmp_path / "g.yaml"
    r = cli("generate", "--obstacles", 6, "--size", 80, 80, 40, "--seed", 3, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "feasible" in r.stdout
    first = out.read_bytes()
    r = cli("generate", "--obstacles", 6, "--size", 80, 80, 40, "--seed", 3, "--out", out)
    assert out.read_bytes() == first
    r = subprocess.run([sys.executable, "-m", "ftastar.cli.main", "plan", str(out), "--json"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    r = cli("generate", "--obstacles", -1)
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "obstacles" in r.stderr


# ------------------------------------------------------------------ spec
def test_spec_validation_names_the_bad_key(tmp_path):
    from ftastar.errors import InputError
    from ftastar.experiments.sweep import expand_runs, expand_sources, spec_from_dict

    base = {"scenarios": [{"generate": {"obstacles": [2, 4], "count": 3}}], "planners": ["astar"]}
    cases = [({"planers": []}, "planers: unknown key"),
             ({"planners": [{"name": "astar", "gird": {}}]}, "planners[0].gird: unknown key"),
             ({"scenarios": [{"generate": {"obstacels": 3}}]}, "generate.obstacels: unknown key"),
             ({"scenarios": [{"file": "a.yaml", "bundled": "paper-6"}]}, "exactly one"),
             ({"planners": ["nope"]}, "unknown planner 'nope'"),
             ({"planners": [{"name": "ft-astar-risk", "grid": {"lamda": [1]}}]}, "planner.lamda"),
             ({"timeout_s": -1}, "timeout_s")]
    for over, needle in cases:
        with pytest.raises(InputError) as e:
            spec = spec_from_dict({**base, **over}, "s.yaml")
            expand_sources(spec, tmp_path, "s.yaml")
            expand_runs(spec, "s.yaml")
        assert needle in str(e.value), (over, str(e.value))
    spec = spec_from_dict({"scenarios": [{"generate": {"obstacles": [2, 4], "count": 3, "seed0": 10}},
                                         {"bundled": "paper-6"}],
                           "planners": ["astar", {"name": "ft-astar-risk", "grid": {"lam": [1, 4]}},
                                        {"name": "rrt", "params": {"max_iterations": 2000}}],
                           "seeds": [0, 1, 2]})
    sources = expand_sources(spec, tmp_path)
    runs = expand_runs(spec)
    assert len(sources) == 7 and {s.seed for s in sources if s.kind == "generate"} == {10, 11, 12}
    assert [(r.planner, r.seed) for r in runs].count(("astar", 0)) == 1
    assert sorted(r.seed for r in runs if r.planner == "rrt") == [0, 1, 2]   # stochastic: all seeds
    assert len(runs) == 1 + 2 + 3
    # one line on stderr, exit 2
    bad = write(tmp_path / "bad.yaml", {**base, "timeout": 3})
    r = cli("sweep", bad, "--db", tmp_path / "x.sqlite")
    assert r.returncode == 2 and "timeout: unknown key" in r.stderr and r.stderr.strip().count("\n") == 0


def test_generated_sources_are_streamed_with_the_generator_keys(tmp_path):
    from ftastar.experiments.generator import params_from_dict, source_key
    from ftastar.experiments.sweep import iter_sources, spec_from_dict

    spec = spec_from_dict({"scenarios": [{"generate": {"obstacles": [2, 5], "count": 10**9, "seed0": 7}}],
                           "planners": ["astar"]})
    it = iter_sources(spec, tmp_path)   # a billion worlds: nothing is built until asked for
    first = [next(it) for _ in range(3)]
    assert [s.seed for s in first] == [7, 8, 9]
    params = params_from_dict({"obstacles": 2})
    assert [s.source_key for s in first] == [source_key(params, s) for s in (7, 8, 9)]


def test_run_key_and_store_are_idempotent(tmp_path):
    from ftastar.experiments.store import ResultStore, run_key

    assert run_key("h", "p", {"a": 1, "b": 2}, 0, None) == run_key("h", "p", {"b": 2, "a": 1}, 0, None)
    assert run_key("h", "p", {}, 0, None) != run_key("h", "p", {}, 1, None)
    assert run_key("h", "p", {}, 0, None) != run_key("h", "p", {}, 0, 1)
    st = ResultStore(tmp_path / "r.sqlite")
    row = {"run_key": "k1", "planner": "astar", "status": "found", "params": {}, "difficulty": {"n_obstacles": 3}}
    assert st.put(None, [row]) == 1 and st.put(None, [row]) == 0
    assert st.put(None, [{**row, "status": "timeout"}], replace_keys={"k1"}) == 1
    assert st.count() == 1 and st.run_keys(("timeout",)) == {"k1"} and st.integrity_ok()
    assert st.con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    st.close()


# ------------------------------------------------------------------ fault tolerance
@pytest.mark.slow
def test_sigkill_of_the_sweep_then_resume(tmp_path):
    spec = write(tmp_path / "spec.yaml", {
        "name": "killme", "scenarios": [{"generate": {"obstacles": [4, 10], "count": 4, "size": [60, 60, 30]}}],
        "planners": ["astar", {"name": "ft-astar-risk", "params": {"lam": 2}}], "timeout_s": 60})
    db = tmp_path / "r.sqlite"
    total = 2 * 4 * 2
    p = spawn("sweep", spec, "--db", db, "--workers", 2)
    try:
        n = wait_rows(db, 2, p)
        os.kill(p.pid, signal.SIGKILL)  # the client, mid-sweep
        p.wait(timeout=30)
    finally:
        kill_group(p)  # its cluster processes too
    n_killed = count_rows(db)
    assert p.returncode == -signal.SIGKILL
    assert 2 <= n <= n_killed < total, (n, n_killed)
    assert integrity(db) == "ok"
    r = cli("sweep", spec, "--db", db, "--workers", 2, "--quiet", timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{n_killed} already in" in r.stderr
    got = rows(db)
    assert len(got) == total == len({x["run_key"] for x in got})
    assert {x["status"] for x in got} <= {"found", "no_path", "limit", "failed"}
    assert integrity(db) == "ok"
    con = sqlite3.connect(db)
    outcomes = [o for (o,) in con.execute("SELECT outcome FROM sweeps ORDER BY id")]
    con.close()
    assert outcomes == ["running", "completed"]  # the killed one never ended


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_killed_dask_worker_loses_no_run(tmp_path):
    import psutil
    from distributed import Client

    dask = BIN / "dask"
    if not dask.exists():
        pytest.skip("dask console script not installed")
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    stack = contextlib.ExitStack()
    logs = [stack.enter_context(open(tmp_path / f"{n}.log", "w")) for n in ("sched", "wA", "wB")]  # noqa: SIM115 (closed by the ExitStack in finally)
    procs = []
    try:
        procs.append(subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                       "--no-dashboard"], stdout=logs[0], stderr=subprocess.STDOUT,
                                      start_new_session=True))
        for name, log in zip(("wA", "wB"), logs[1:]):
            procs.append(subprocess.Popen([str(dask), "worker", addr, "--nthreads", "1", "--no-nanny",
                                           "--no-dashboard", "--name", name, "--death-timeout", "60"],
                                          stdout=log, stderr=subprocess.STDOUT, start_new_session=True))
        c = Client(addr, timeout=60)
        c.wait_for_workers(2, timeout=60)
        a_addr = next(a for a, w in c.scheduler_info()["workers"].items() if w["name"] == "wA")
        wa = procs[1]
        spec = write(tmp_path / "spec.yaml", {
            "name": "workerkill", "scenarios": [{"generate": {"obstacles": [6], "count": 10, "size": [80, 80, 40]}}],
            "planners": ["astar", {"name": "ft-astar-risk", "params": {"lam": 2}}], "timeout_s": 60})
        db = tmp_path / "r.sqlite"
        p = spawn("sweep", spec, "--db", db, "--scheduler", addr, "--quiet")
        procs.append(p)
        wait_rows(db, 2, p)
        t0 = time.monotonic()
        while not c.processing().get(a_addr) and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        assert c.processing().get(a_addr), "worker A never got a task"
        runner_children = [ch.pid for ch in psutil.Process(wa.pid).children()]
        assert runner_children  # its planning child
        os.kill(wa.pid, signal.SIGKILL)  # worker A dies in the middle of a task
        _out, err = p.communicate(timeout=240)
        c.close()
        assert p.returncode == 0, err
        got = rows(db)
        assert len(got) == 20 == len({x["run_key"] for x in got})
        assert all(x["status"] == "found" for x in got), [(x["status"], x["error"]) for x in got if x["status"] != "found"]
        assert integrity(db) == "ok"
        # the killed worker's planning child did not outlive it (PR_SET_PDEATHSIG)
        time.sleep(1.0)
        for pid in runner_children:
            assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    finally:
        for pr in reversed(procs):
            kill_group(pr)
        stack.close()


@pytest.mark.slow
def test_timeouts_crashes_and_infeasible_worlds_are_rows(tmp_path):
    small_world(tmp_path)
    small_world(tmp_path, "walled-in", start=(27, 10, 15))  # start inside the box
    spec = write(tmp_path / "spec.yaml", {
        "name": "faults", "scenarios": [{"file": "small.yaml"}, {"file": "walled-in.yaml"}],
        "planners": ["test-spin", "test-crash", "test-segv", "astar"], "imports": [TEST_PLANNERS],
        "timeout_s": 3})
    db = tmp_path / "r.sqlite"
    r = cli("sweep", spec, "--db", db, "--workers", 1, "--quiet")
    assert r.returncode == 0, r.stderr
    got = {(x["scenario_name"], x["planner"]): x for x in rows(db)}
    assert len(got) == 8
    assert got["small", "test-spin"]["status"] == "timeout" and "time limit of 3 s" in got["small", "test-spin"]["error"]
    assert got["small", "test-crash"]["status"] == "error" and "deliberate planner crash" in got["small", "test-crash"]["error"]
    assert got["small", "test-segv"]["status"] == "error" and "SIGSEGV" in got["small", "test-segv"]["error"]
    # the same worker went on planning after the killed run and the crashed process
    a = got["small", "astar"]
    assert a["status"] == "found" and a["length_m"] > 40 and a["worker"] == got["small", "test-spin"]["worker"]
    for pl in ("test-spin", "test-crash", "test-segv", "astar"):
        x = got["walled-in", pl]
        assert x["status"] == "infeasible" and "inside" in x["error"]
    # --retry-failed re-runs only the error/timeout rows, replacing them (resume is tested above)
    r = cli("sweep", spec, "--db", db, "--workers", 1, "--quiet", "--retry-failed", "--timeout", 2)
    assert r.returncode == 0, r.stderr
    assert "3 new" in r.stdout
    again = {(x["scenario_name"], x["planner"]): x for x in rows(db)}
    assert len(again) == 8 and again["small", "test-spin"]["time_limit_s"] == 2.0


@pytest.mark.slow
def test_same_spec_same_rows_and_results_cli(tmp_path):
    from ftastar.experiments.store import NONDETERMINISTIC

    small_world(tmp_path)
    small_world(tmp_path, "small2", start=(12, 30, 12))
    body = {"name": "det", "scenarios": [{"file": "small.yaml"}, "small2.yaml",
                                         {"generate": {"obstacles": [3, 9], "count": 1, "size": [60, 60, 30]}}],
            "planners": [{"name": "astar", "grid": {"heuristic_weight": [1.0, 1.5]}},
                         {"name": "ft-astar-risk", "params": {"lam": 2}},
                         {"name": "rrt", "params": {"max_iterations": 3000, "max_time_s": None}}],
            "seeds": [0, 1], "timeout_s": 60}
    s1 = write(tmp_path / "a.yaml", body)
    s2 = write(tmp_path / "b.yaml", {**body, "tasks": "per-run"})
    d1, d2 = tmp_path / "a.sqlite", tmp_path / "b.sqlite"
    r = cli("sweep", s1, "--db", d1, "--workers", 1, "--quiet")
    assert r.returncode == 0, r.stderr
    r = cli("sweep", s2, "--db", d2, "--workers", 2, "--quiet")
    assert r.returncode == 0, r.stderr
    a, b = rows(d1), rows(d2)
    assert len(a) == len(b) == 4 * (2 + 1 + 2)
    def strip(rs):
        return [{k: v for k, v in x.items() if k not in NONDETERMINISTIC} for x in rs]

    assert strip(a) == strip(b)
    assert {x["seed"] for x in a if x["planner"] == "rrt"} == {0, 1}
    # results: summary, export, plot
    r = cli("results", d1, "--summary")
    assert r.returncode == 0, r.stderr
    assert 'astar {"heuristic_weight":1.5}' in r.stdout and "success" in r.stdout and "length_ratio" in r.stdout
    r = cli("results", d1, "--export", tmp_path / "x.parquet", "--plot", tmp_path / "p.png")
    assert r.returncode == 0, r.stderr
    import pandas as pd

    df = pd.read_parquet(tmp_path / "x.parquet")
    assert len(df) == len(a) and {"run_key", "status", "length_m", "n_obstacles"} <= set(df.columns)
    assert (tmp_path / "p.png").stat().st_size > 10_000
    r = cli("results", d1, "--export", tmp_path / "x.csv")
    assert r.returncode == 0 and len(pd.read_csv(tmp_path / "x.csv")) == len(a)
    r = cli("results", d1, "--by", "nope")
    assert r.returncode == 2 and "available" in r.stderr


def test_commands_through_ftastar(tmp_path):
    """``ftastar generate|sweep|results`` are commands of the ``ftastar`` parser."""
    r = subprocess.run([sys.executable, "-m", "ftastar.cli.main", "generate", "--help"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "g.yaml"
    r = subprocess.run([sys.executable, "-m", "ftastar.cli.main", "generate", "--obstacles", "4", "--seed", "1",
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    bad = write(tmp_path / "bad.yaml", {"scenarios": ["x.yaml"], "planners": ["astar"], "extra": 1})
    r = subprocess.run([sys.executable, "-m", "ftastar.cli.main", "sweep", str(bad)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "extra: unknown key" in r.stderr


def test_failed_generated_worlds_keep_a_standin_identity(tmp_path):
    """A generated world whose build failed has no content hash: its rows use a stand-in key,
    resume skips them, --retry-failed re-sends them and the real rows supersede them."""
    from ftastar.experiments.generator import GENERATOR_VERSION
    from ftastar.experiments.store import ResultStore, run_key
    from ftastar.experiments.sweep import plan_sweep, result_row, scenario_row, spec_from_dict, standin_hash

    spec = spec_from_dict({"scenarios": [{"generate": {"obstacles": 3, "size": [40, 40, 30], "count": 1}}],
                           "planners": ["astar"]})
    st = ResultStore(tmp_path / "r.sqlite")
    plan = plan_sweep(spec, tmp_path, st)
    task = plan.tasks[0]
    src = task["source"]
    info = {"scenario_hash": standin_hash(src["source_key"]), "difficulty": {}}
    st.put(None, [result_row(task, info, task["runs"][0], {"status": "timeout", "error": "x"}, 1.0)])
    assert plan_sweep(spec, tmp_path, st).tasks == []                       # resume: kept
    again = plan_sweep(spec, tmp_path, st, retry_failed=True)
    assert len(again.tasks) == 1                                            # retried
    real = {"scenario_hash": "abc", "scenario_name": "g", "yaml": "name: g", "difficulty": {}}
    st.put(scenario_row(task, real), [result_row(task, real, task["runs"][0], {"status": "found"}, 1.0)])
    keys = st.run_keys()
    assert keys == {run_key("abc", "astar", {}, 0, GENERATOR_VERSION)} and st.count() == 1
    assert plan_sweep(spec, tmp_path, st).tasks == []
    st.close()


# ------------------------------------------------------------------ signals
def _session_pids(sid: int) -> list[int]:
    import psutil

    out = []
    for pr in psutil.process_iter(["pid"]):
        with contextlib.suppress(Exception):
            if os.getsid(pr.pid) == sid and pr.status() != psutil.STATUS_ZOMBIE:
                out.append(pr.pid)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("how", ["ctrl-c", "ctrl-c-at-start-up", "sigterm"])
def test_interrupted_sweep_stops_cleanly_and_resumes(tmp_path, how):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) or SIGTERM (to the client only):
    exit 130/143, no traceback from the client, the workers or the planning children, the sweep marked
    ``interrupted``, no process left behind, and a rerun completes with one row per run key."""
    spec = write(tmp_path / "spec.yaml", {
        "name": "sig", "scenarios": [{"generate": {"obstacles": 4, "count": 6, "size": [50, 50, 30]}}],
        "planners": ["astar", "test-spin"], "imports": [TEST_PLANNERS], "timeout_s": 2})
    db = tmp_path / "r.sqlite"
    p = subprocess.Popen([sys.executable, "-m", "ftastar.cli.main", "sweep", str(spec), "--db", str(db),
                          "--workers", "2", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         start_new_session=True, preexec_fn=default_signals)
    try:
        if how == "ctrl-c-at-start-up":
            first = p.stderr.readline()  # the plan line, printed just before the cluster starts
            assert b"to do in" in first, first
            time.sleep(1.0)
        else:
            wait_rows(db, 2, p)
        if how == "sigterm":
            os.kill(p.pid, signal.SIGTERM)
        else:
            os.killpg(p.pid, signal.SIGINT)
        _out, err = p.communicate(timeout=120)
    finally:
        kill_group(p)
    text = err.decode("utf-8", "replace")
    assert p.returncode in ((130,) if how != "sigterm" else (130, 143)), text[-3000:]
    assert "Traceback" not in text and "KeyboardInterrupt" not in text and "leaked" not in text, text[-3000:]
    assert "interrupted" in text.strip().splitlines()[-1]
    time.sleep(1.0)
    assert _session_pids(p.pid) == []  # workers and planning children ended with the client
    con = sqlite3.connect(db)
    outcomes = [o for (o,) in con.execute("SELECT outcome FROM sweeps ORDER BY id")]
    con.close()
    assert outcomes == ["interrupted"]
    assert integrity(db) == "ok"
    r = cli("sweep", spec, "--db", db, "--workers", 2, "--quiet", timeout=300)
    assert r.returncode == 0, r.stderr
    got = rows(db)
    assert len(got) == 12 == len({x["run_key"] for x in got})
    con = sqlite3.connect(db)
    outcomes = [o for (o,) in con.execute("SELECT outcome FROM sweeps ORDER BY id")]
    con.close()
    assert outcomes == ["interrupted", "completed"]
