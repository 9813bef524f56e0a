"""``ftastar sweep``: many scenarios x planners x parameters x seeds on dask.distributed.

One concern per module (docs/sweeps.md has the user's view):

* :mod:`.spec` -- the spec's schema and reading it (YAML through :mod:`ftastar.yaml_io`);
* :mod:`.expand` -- the spec multiplied out into sources, runs and tasks, with the
  size cap :data:`MAX_RUNS` checked before anything is expanded;
* :mod:`.runner` -- the long-lived, killable planning child process of each
  worker thread (deadlines by SIGKILL, ``PR_SET_PDEATHSIG``, SIGINT ignored);
* :mod:`.tasks` -- one task -> one row per run (every outcome is a row);
* :mod:`.client` -- the dask client: resume, submit, commit, stop cleanly on
  Ctrl-C/SIGTERM (the sweep is then marked ``interrupted``).

The names below are the public surface; import them from here.
"""

from __future__ import annotations

from .client import (
    CONNECT_TIMEOUT_S,
    LIGHT_CONFIG,
    STATUSES,
    SweepOutcome,
    check_scheduler_address,
    run_sweep,
)
from .expand import (
    MAX_RUNS,
    Plan,
    RunConfig,
    Source,
    check_size,
    count_runs,
    expand_runs,
    expand_sources,
    iter_sources,
    out_key,
    plan_sweep,
    standin_hash,
)
from .runner import CHILD_COMMAND, STARTUP_TIMEOUT_S, Runner, checkout, runner_main, warm_planners, warm_runners
from .spec import PlannerEntry, SourceEntry, SweepSpec, import_extra, load_spec, resolve_imports, spec_from_dict
from .tasks import execute_task, execute_with, failed_task, result_row, scenario_row

__all__ = [
    "CHILD_COMMAND", "CONNECT_TIMEOUT_S", "LIGHT_CONFIG", "MAX_RUNS", "STARTUP_TIMEOUT_S", "STATUSES",
    "Plan", "PlannerEntry", "RunConfig", "Runner", "Source", "SourceEntry", "SweepOutcome", "SweepSpec",
    "check_scheduler_address", "check_size", "checkout", "count_runs", "execute_task", "execute_with",
    "expand_runs", "expand_sources", "failed_task", "import_extra", "iter_sources", "load_spec", "out_key",
    "plan_sweep", "resolve_imports", "result_row", "run_sweep", "runner_main", "scenario_row", "spec_from_dict",
    "standin_hash", "warm_planners", "warm_runners",
]
