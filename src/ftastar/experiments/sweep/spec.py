"""The sweep spec: its pydantic schema, reading it from YAML, and the ``imports`` it names.

A spec (docs/sweeps.md) lists scenario sources (``file``, ``bundled``,
``scenario`` = file or bundled name, ``generate`` = generator parameters where a
list is a grid axis, with ``count`` worlds per grid point from ``seed0``),
planners with ``params`` and a ``grid``, ``seeds`` for stochastic planners, a
per-run ``timeout_s``, ``imports`` (modules or .py files every worker imports,
e.g. to register extra planners) and the task granularity.  Unknown keys are
errors.  The file is read through :mod:`ftastar.yaml_io` (UTF-8 only, duplicate
keys, alias bombs and depth refused).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ...errors import InputError
from ...yaml_io import load_yaml_text, read_text_file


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
    #: fly the plan against the scenario's ``truth:`` -- blind, or sensing and replanning (issue #16)
    flight: Literal["blind", "replan"] | None = None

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
    """Read and validate a sweep spec file.

    Parameters
    ----------
    path : str or Path
        The spec YAML.

    Returns
    -------
    (SweepSpec, str, Path)
        The spec, its exact text (stored with the sweep) and the directory that
        relative paths in it are resolved against.

    Raises
    ------
    InputError
        Missing, binary (non-UTF-8), oversized or malformed file, an alias bomb,
        or a spec that does not validate; the message names the file.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("spec", f"{str(path)!r} is not a file")
    text = read_text_file(p, str(p))
    d = load_yaml_text(text, str(p))
    return spec_from_dict(d, str(p)), text, p.resolve().parent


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
            if spec is None or spec.loader is None or not Path(ent).is_file():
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


