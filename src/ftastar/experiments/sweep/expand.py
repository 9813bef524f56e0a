"""Expanding a sweep spec into scenario sources, planner runs and tasks (with the size cap).

A spec multiplies out (generator grid points x worlds per point, planner grid
points x seeds); :func:`count_runs` computes the total arithmetically from the
spec alone and :func:`check_size` refuses a sweep of more than :data:`MAX_RUNS`
runs *before* anything is expanded, so ``generate: {count: 100000000}`` is a
one-line error even under ``--dry-run``, not an exhausted memory.  Generated
sources are produced lazily, grid point by grid point.

Tasks carry descriptions only -- a scenario dict or generator parameters plus a
seed, and the list of (planner, params, seed) runs -- never arrays.  A task is,
by default, one scenario with all its runs, so the world is built (or generated)
once and shared by every planner of the task.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import InputError
from ...formatting import clip_message
from ...planners.registry import is_stochastic, make_planner
from ..generator import GENERATOR_VERSION, GeneratorParams, params_from_dict, source_key
from ..store import FAILED, ResultStore, canonical_json, run_key
from .spec import SweepSpec, import_extra, resolve_imports

#: The most runs (scenarios x planner runs) one sweep may expand to; larger sweeps are refused
#: before expansion.  Split such a study into several sweeps writing to the same ``--db``.
MAX_RUNS = 1_000_000


@dataclass(frozen=True)
class RunConfig:
    """One planner run of a sweep: planner name, parameters, seed."""

    planner: str
    params: dict
    seed: int
    #: ``None``: plan only; ``"blind"`` / ``"replan"``: fly the plan against the scenario's truth
    #: (:func:`ftastar.autonomy.fly_with_replanning`)
    flight: str | None = None

    @property
    def label(self) -> str:
        """The run's planner column: the planner, plus ``+blind`` / ``+replan`` for a flight."""
        return self.planner if self.flight is None else f"{self.planner}+{self.flight}"

    def as_dict(self) -> dict:
        out = {"planner": self.planner, "params": self.params, "seed": self.seed, "label": self.label}
        if self.flight is not None:
            out["flight"] = self.flight
        return out


@dataclass(slots=True)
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


_SEQ_FIELDS = {"size", "size_range"}
_DICT_FIELDS = {"shapes", "vehicle", "map_error"}


def standin_hash(source_key: str) -> str:
    """Identity of a generated world whose content hash is unknown because generating it failed."""
    return f"unbuilt:{source_key}"


@dataclass(frozen=True)
class _GenerateGrid:
    """A ``generate:`` entry checked but not expanded: grid axes, fixed values and world seeds."""

    where: str
    axes: dict[str, list]
    fixed: dict[str, Any]
    seeds: range | list[int]

    @property
    def n_sources(self) -> int:
        return math.prod([len(v) for v in self.axes.values()]) * len(self.seeds)


def _generate_grid(gen: dict, where: str) -> _GenerateGrid:
    gen = dict(gen)
    count = gen.pop("count", 1)
    seed0 = gen.pop("seed0", 0)
    seeds = gen.pop("seeds", None)
    if not isinstance(count, int) or isinstance(count, bool) or count < 1:
        raise InputError(f"{where}.count", clip_message(f"must be an integer >= 1 (got {count!r})"))
    if not isinstance(seed0, int) or isinstance(seed0, bool) or seed0 < 0:
        raise InputError(f"{where}.seed0", clip_message(f"must be an integer >= 0 (got {seed0!r})"))
    if seeds is not None and (not isinstance(seeds, list) or not all(isinstance(s, int) and s >= 0 for s in seeds)):
        raise InputError(f"{where}.seeds", clip_message(f"must be a list of integers >= 0 (got {seeds!r})"))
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
    return _GenerateGrid(where, axes, fixed, seeds if seeds is not None else range(seed0, seed0 + count))


def _generate_sources(grid: _GenerateGrid) -> Iterator[Source]:
    """The sources of a ``generate:`` entry, one grid point at a time (lazily)."""
    names = list(grid.axes)
    for combo in itertools.product(*[grid.axes[k] for k in names]):
        point = dict(zip(names, combo))
        params = params_from_dict({**grid.fixed, **point}, grid.where)
        canon = params.canonical()
        diff: dict[str, Any] = {"obstacles": None if params.density is not None else params.obstacles,
                                "density": params.density, "clutter": params.clutter}
        if params.current != "none":  # so results group by current type and strength (--by current_ratio)
            diff.update(current=params.current, current_ratio=params.current_ratio)
        if params.map_error is not None:  # so results group by how wrong the prior was (--by map_drop_fraction)
            diff.update(map_drop_fraction=params.map_error.drop_fraction, map_drop_count=params.map_error.drop_count,
                        map_shift_fraction=params.map_error.shift_fraction, map_shift_m=params.map_error.shift_m,
                        map_unseen_count=params.map_error.unseen_count)
        for k, v in point.items():
            if k not in _DICT_FIELDS:
                diff[k] = v
        label = f"generate[{canonical_json(point)}]"
        # source_key(params, seed) hashes the parameters each time; they are the same for every seed of
        # a grid point, so hash once and append the seed (tests check the keys equal source_key's)
        prefix = source_key(params, 0).rsplit(":", 1)[0]
        for s in grid.seeds:
            yield Source("generate", f"{prefix}:{int(s)}", f"{label} seed {s}", generator=canon, seed=int(s),
                         difficulty=diff)  # shared by the seeds of a grid point; readers copy it


def _planner_seeds(spec: SweepSpec, i: int) -> list[int]:
    ent = spec.planners[i]
    return ent.seeds if ent.seeds is not None else (spec.seeds if is_stochastic(ent.name) else [0])


def count_runs(spec: SweepSpec, where: str = "spec") -> tuple[int, int]:
    """Upper bounds of (scenario sources, planner runs) of a spec, multiplied out without expanding.

    Duplicates (the same world or run listed twice) are counted as often as they
    are listed, so the true numbers can only be smaller.
    """
    n_src = 0
    for i, ent in enumerate(spec.scenarios):
        if ent.generate is not None:
            n_src += _generate_grid(ent.generate, f"{where}: scenarios[{i}].generate").n_sources
        else:
            n_src += 1
    n_runs = 0
    for i, pl in enumerate(spec.planners):
        n_runs += math.prod([len(v) for v in pl.grid.values()]) * len(_planner_seeds(spec, i))
    return n_src, n_runs


def check_size(spec: SweepSpec, where: str = "spec", max_runs: int = MAX_RUNS) -> int:
    """Refuse a spec that multiplies out to more than ``max_runs`` runs; returns the (upper-bound) count.

    Raises
    ------
    InputError
        Naming the spec, the scenario and planner-run counts and the maximum.
    """
    n_src, n_runs = count_runs(spec, where)
    total = n_src * n_runs
    if total > max_runs:
        raise InputError(where, f"the sweep expands to {total:,} runs ({n_src:,} scenarios x {n_runs:,} planner runs); "
                                f"at most {max_runs:,} runs per sweep: lower count/seeds/grid sizes or split it into "
                                "several sweeps over the same --db")
    return total


def _scenario_target(ent: Any, base: Path, loc: str) -> str:
    """What :func:`~ftastar.world.scenario.load_scenario` is given for a ``file``, ``bundled`` or ``scenario`` entry."""
    from ...world.scenario import bundled_dir, bundled_names

    if ent.file is not None:
        p = Path(ent.file)
        p = p if p.is_absolute() else base / p
        if not p.is_file():
            raise InputError(f"{loc}.file", f"{ent.file!r} is not a file")
        return str(p)
    if ent.bundled is not None:
        if ent.bundled not in bundled_names():
            raise InputError(f"{loc}.bundled", f"unknown bundled scenario {ent.bundled!r}; bundled: {', '.join(bundled_names())}")
        return str(bundled_dir() / f"{ent.bundled}.yaml")
    p = Path(ent.scenario)
    return str(base / p) if not p.is_absolute() and (base / p).is_file() else ent.scenario


def iter_sources(spec: SweepSpec, base: Path, where: str = "spec") -> Iterator[Source]:
    """The scenario sources of a spec, each world once, produced lazily.

    Scenario files are read by :func:`~ftastar.world.scenario.load_scenario`
    through :mod:`ftastar.yaml_io` (alias bombs, binary files and duplicate keys
    are refused naming the entry and the file).
    """
    from ...world.scenario import load_scenario

    seen: set[str] = set()
    for i, ent in enumerate(spec.scenarios):
        loc = f"{where}: scenarios[{i}]"
        if ent.generate is not None:
            gen: Iterator[Source] = _generate_sources(_generate_grid(ent.generate, f"{loc}.generate"))
        else:
            target = _scenario_target(ent, base, loc)
            try:
                sc = load_scenario(target)
            except InputError as err:
                raise InputError(f"{loc} ({err.field})", err.problem) from None
            h = sc.content_hash()
            gen = iter([Source("scenario", f"scenario:{h}", sc.name, scenario=sc.model_dump(mode="json"),
                               source_path=sc.source_path, scenario_hash=h,
                               difficulty={"n_obstacles": len(sc.world.obstacles)})])
        for s in gen:
            if s.source_key not in seen:  # the same world listed twice runs once
                seen.add(s.source_key)
                yield s


def expand_sources(spec: SweepSpec, base: Path, where: str = "spec") -> list[Source]:
    """The scenario sources of a spec as a list (see :func:`iter_sources`); refuses oversized specs first."""
    check_size(spec, where)
    return list(iter_sources(spec, base, where))


def expand_runs(spec: SweepSpec, where: str = "spec", validate: bool = True) -> list[RunConfig]:
    """The planner runs of a spec, each (planner, params, seed) once; ``validate`` builds each planner once."""
    out: list[RunConfig] = []
    for i, ent in enumerate(spec.planners):
        names = list(ent.grid)
        seeds = _planner_seeds(spec, i)
        for combo in itertools.product(*[ent.grid[k] for k in names]):
            params = {**ent.params, **dict(zip(names, combo))}
            try:
                canonical_json(params)
            except (TypeError, ValueError):
                raise InputError(f"{where}: planners[{i}]",
                                 clip_message(f"parameters must be plain YAML values (got {params!r})")) from None
            if validate:
                try:
                    make_planner(ent.name, **params)
                except InputError as err:
                    raise InputError(f"{where}: planners[{i}] ({err.field})", err.problem) from None
            for s in seeds:
                out.append(RunConfig(ent.name, params, int(s), ent.flight))
    uniq = list(dict.fromkeys(out_key(r) for r in out))
    by = {out_key(r): r for r in out}
    return [by[k] for k in uniq]


def out_key(r: RunConfig) -> str:
    """The identity of a planner run within a sweep (planner, canonical params, seed)."""
    return canonical_json([r.label, r.params, r.seed])


@dataclass
class Plan:
    """A spec expanded against a store: its sources and runs, the tasks still to do, counts.

    ``sources`` and ``tasks`` are empty when :func:`plan_sweep` only counted
    (``build_tasks=False``); ``n_sources`` and ``n_tasks`` always hold the counts.
    """

    spec: SweepSpec
    sources: list[Source]
    runs: list[RunConfig]
    tasks: list[dict]
    planned: int
    skipped: int
    imports: list[str]
    n_sources: int = 0
    n_tasks: int = 0


def plan_sweep(spec: SweepSpec, base: Path, store: ResultStore, timeout_s: float | None = None,
               retry_failed: bool = False, where: str = "spec", build_tasks: bool = True) -> Plan:
    """Expand a spec against a store: which runs remain, grouped into tasks.

    Parameters
    ----------
    spec : SweepSpec
        The validated spec.
    base : Path
        Directory that relative paths of the spec are resolved against.
    store : ResultStore
        The results store (its run keys are skipped: resume).
    timeout_s : float, optional
        Per-run time limit, s, overriding the spec's ``timeout_s``.
    retry_failed : bool
        Re-plan stored ``error``/``timeout`` runs.
    where : str
        The spec's name in messages.
    build_tasks : bool
        False: only count (``--dry-run``); sources are streamed and neither they
        nor the tasks are kept, so a large sweep is counted in little memory.

    Returns
    -------
    Plan
    """
    check_size(spec, where)  # before the imports, the scenario files and the store are touched
    imports = resolve_imports(spec, base)
    import_extra(imports)
    runs = expand_runs(spec, where)
    limit = float(timeout_s if timeout_s is not None else spec.timeout_s)
    done = store.run_keys()
    if retry_failed:
        done -= store.run_keys(FAILED)
    sources: list[Source] = []
    tasks: list[dict] = []
    n_sources = n_tasks = skipped = 0
    as_dicts = {out_key(r): r.as_dict() for r in runs}  # one dict per run, shared by the tasks (never mutated)
    all_runs = list(as_dicts.values())
    for src in iter_sources(spec, base, where):
        n_sources += 1
        if build_tasks:
            sources.append(src)
        h = src.scenario_hash
        if h is None:
            known = store.scenario_for_source(src.source_key)
            # not generated yet, or only failed so far: rows then carry the stand-in identity
            h = known["scenario_hash"] if known else standin_hash(src.source_key)
        todo = [r for r in runs if run_key(h, r.label, r.params, r.seed, src.generator_version) not in done]
        skipped += len(runs) - len(todo)
        if not todo:
            continue
        n_tasks += 1 if spec.tasks == "per-scenario" else len(todo)
        if not build_tasks:
            continue
        payload = src.payload()
        if spec.tasks == "per-scenario":
            groups = [all_runs if len(todo) == len(runs) else [as_dicts[out_key(r)] for r in todo]]
        else:
            groups = [[as_dicts[out_key(r)]] for r in todo]
        for g in groups:
            tasks.append({"source": payload, "runs": g, "timeout_s": limit, "imports": imports, "sweep": spec.name})
    return Plan(spec, sources, runs, tasks, n_sources * len(runs), skipped, imports, n_sources, n_tasks)
