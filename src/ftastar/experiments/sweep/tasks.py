"""One sweep task -> its rows: run a task's world and planners through a runner, build the stored rows.

A task's world is prepared once in the runner child (outside the runs' time
limits), then each run is one request.  Every outcome is a row -- found, no
path, infeasible world, timeout (the child killed), error (an exception or a
dead child) -- never an exception out of :func:`execute_task`.
"""

from __future__ import annotations

import os
import socket
import time

from ..generator import GENERATOR_VERSION
from ..store import METRICS, canonical_json, run_key, utcnow
from .expand import standin_hash
from .runner import Runner, checkout


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return f"{get_worker().address} pid {os.getpid()}"
    except Exception:
        return f"local pid {os.getpid()}"


def result_row(task: dict, info: dict, run: dict, out: dict, limit: float) -> dict:
    """The stored row of one run (:data:`ftastar.experiments.store.RUN_COLUMNS`).

    Parameters
    ----------
    task : dict
        The task (from :func:`plan_sweep`) the run belongs to.
    info : dict
        The world's identity: ``scenario_hash``, ``scenario_name``, ``difficulty``, ...
    run : dict
        ``planner``, ``params``, ``seed``.
    out : dict
        The outcome: ``status`` and, where known, metrics, times, ``error``.
    limit : float
        The run's time limit, s.
    """
    from ... import __version__

    src = task["source"]
    gv = GENERATOR_VERSION if src["kind"] == "generate" else None
    h = info.get("scenario_hash")
    metrics = out.get("metrics") or {}
    diff = info.get("difficulty") or src.get("difficulty") or {}
    row = {
        "run_key": run_key(h, run.get("label", run["planner"]), run["params"], run["seed"], gv),
        "sweep": task.get("sweep"), "scenario_hash": h, "scenario_name": info.get("scenario_name"),
        "source_key": src["source_key"], "generator_version": gv, "planner": run.get("label", run["planner"]),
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
        # the objective asked for (a planner's fallback may report none of its own)
        "objective": run["params"].get("objective") or metrics.get("objective"),
        "travel_feasible": metrics.get("travel_feasible"),
    }
    return row


def scenario_row(task: dict, info: dict) -> dict:
    """The stored row of a task's world (:data:`ftastar.experiments.store.SCENARIO_COLUMNS`)."""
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
    with checkout() as runner:
        return execute_with(task, runner)


def execute_with(task: dict, runner: Runner) -> dict:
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
            rows.append(result_row(task, info_fail, run, {"status": st, "error": info}, limit))
        return {"scenario": scenario_row(task, info_fail) if info_fail.get("yaml") is not None else None, "rows": rows}
    for run in task["runs"]:
        if info.get("feasible") is False:
            rows.append(result_row(task, info, run, {"status": "infeasible", "error": info.get("reason")}, limit))
            continue
        if runner.generation != gen_seen or not runner.alive():
            # the child was replaced after a timeout: rebuild the world outside the next run's limit
            pst, pinfo = prepare_world()
            gen_seen = runner.generation
            if pst != "ok":
                rows.append(result_row(task, info, run, {"status": pst, "error": pinfo}, limit))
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
        rows.append(result_row(task, info, run, out, limit))
    return {"scenario": scenario_row(task, info), "rows": rows}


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
        from ...world.scenario import scenario_from_dict
        from ..generator import scenario_yaml

        sc = scenario_from_dict(src["scenario"], src.get("source_path"))
        return {"scenario_hash": sc.content_hash(), "scenario_name": sc.name, "feasible": None,
                "difficulty": dict(src.get("difficulty") or {}), "yaml": scenario_yaml(sc)}
    except Exception as err:  # pragma: no cover - defensive
        return {"scenario_hash": f"unknown:{src['source_key']}", "scenario_name": src.get("label"),
                "difficulty": dict(src.get("difficulty") or {}), "reason": str(err)}


def failed_task(task: dict, text: str) -> dict:
    """The result of a task that produced nothing (its worker died, ...): an ``error`` row per run."""
    info = _fallback_info(task["source"])
    rows = [result_row(task, info, run, {"status": "error", "error": text}, float(task["timeout_s"])) for run in task["runs"]]
    return {"scenario": scenario_row(task, info) if info.get("yaml") is not None else None, "rows": rows}
