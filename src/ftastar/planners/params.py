"""Declared planner parameters: name, type, default, range and a one-line doc, validated in one place.

As OMPL's ``ParamSet``, every planner declares what it can be told.  The same
declaration validates ``--param`` values, a scenario's ``planner:`` section and
sweep grids (types, ranges, choices, unknown names: one :class:`~ftastar.errors.InputError`
naming the parameter), fills the defaults, and prints ``--help-params``.

Values arriving from YAML are accepted in the forms YAML produces: a number
written ``1e5`` is a string in YAML 1.1, so numeric strings are parsed as numbers
(and ``1e400``, which overflows to infinity, is refused as not finite).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..errors import InputError
from ..formatting import clip_message

_KINDS = ("float", "int", "bool", "str", "mapping")


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    Attributes
    ----------
    name : str
    kind : {"float", "int", "bool", "str", "mapping"}
    default : any
        The value used when the parameter is not given (``None`` allowed when ``optional``).
    doc : str
        One line: what it does, with its unit.
    lo, hi : float, optional
        Inclusive bounds (``lo_open``/``hi_open`` make them strict).
    choices : tuple, optional
        The allowed values (for ``str`` and ``int``).
    optional : bool
        ``None`` (YAML ``null``) is allowed and means "not set" (see ``doc``).
    keys : ParamSet, optional
        For ``mapping``: the parameters the mapping may hold (validated likewise).
    """

    name: str
    kind: str
    default: Any
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple | None = None
    optional: bool = False
    keys: ParamSet | None = None

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"Param {self.name}: kind must be one of {_KINDS}")

    # ------------------------------------------------------------------ text
    def allowed(self) -> str:
        """The allowed values in words (for messages and ``--help-params``)."""
        if self.choices is not None:
            s = "one of " + ", ".join(repr(c) if isinstance(c, str) else str(c) for c in self.choices)
        elif self.kind in ("float", "int"):
            parts = []
            if self.lo is not None:
                parts.append(f"{'>' if self.lo_open else '>='} {_num(self.lo)}")
            if self.hi is not None:
                parts.append(f"{'<' if self.hi_open else '<='} {_num(self.hi)}")
            what = "an integer" if self.kind == "int" else "a finite number"
            s = what + (" " + " and ".join(parts) if parts else "")
        elif self.kind == "bool":
            s = "true or false"
        elif self.kind == "mapping":
            s = "a mapping" + (f" of {', '.join(self.keys.names())}" if self.keys is not None else "")
        else:
            s = "a string"
        return s + (", or null" if self.optional else "")

    # ------------------------------------------------------------ validation
    def validate(self, value: Any, where: str) -> Any:
        """The value converted to the declared type, or InputError naming ``where``."""
        if value is None:
            if self.optional:
                return None
            raise InputError(where, f"must be {self.allowed()}; got null")
        bad = InputError(where, clip_message(f"must be {self.allowed()}; got {value!r}"))
        if self.kind == "bool":
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            raise bad
        if self.kind == "str":
            if not isinstance(value, str):
                raise bad
            if self.choices is not None and value not in self.choices:
                raise bad
            return value
        if self.kind == "mapping":
            if not isinstance(value, Mapping):
                raise bad
            if self.keys is None:
                return dict(value)
            return self.keys.validate(value, where)
        # numbers
        if isinstance(value, (bool, np.bool_)):
            raise bad
        if isinstance(value, str):
            try:
                value = float(value.strip())
            except ValueError:
                raise bad from None
        if not isinstance(value, (int, float, np.integer, np.floating)):
            raise bad
        x = float(value)
        if not math.isfinite(x):
            raise bad
        v: int | float
        if self.kind == "int":
            if x != math.floor(x) or abs(x) > 2**63 - 1:
                raise bad
            v = int(value) if isinstance(value, (int, np.integer)) else int(x)
        else:
            v = x
        if self.choices is not None and v not in self.choices:
            raise bad
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            raise bad
        if self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi):
            raise bad
        return v


class ParamSet:
    """An ordered set of :class:`Param` declarations.

    Parameters
    ----------
    *params : Param
    """

    def __init__(self, *params: Param):
        self._params: dict[str, Param] = {}
        for p in params:
            if p.name in self._params:
                raise ValueError(f"parameter {p.name!r} declared twice")
            self._params[p.name] = p

    def __iter__(self) -> Iterator[Param]:
        return iter(self._params.values())

    def __contains__(self, name: object) -> bool:
        return name in self._params

    def __getitem__(self, name: str) -> Param:
        return self._params[name]

    def names(self) -> list[str]:
        return list(self._params)

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self}

    def extend(self, *params: Param, drop: tuple[str, ...] = ()) -> ParamSet:
        """A new set: these declarations plus ``params`` (replacing same names), without ``drop``."""
        merged = {k: v for k, v in self._params.items() if k not in drop}
        for p in params:
            merged[p.name] = p
        return ParamSet(*merged.values())

    def validate(self, values: Mapping[str, Any], where: str = "planner") -> dict[str, Any]:
        """Defaults overlaid with ``values``, each validated; InputError names ``where.<key>``.

        Parameters
        ----------
        values : mapping
            The given parameters (names must be declared).
        where : str
            Prefix of the field in messages, e.g. ``"planner"`` or ``"planner.field"``.
        """
        if not isinstance(values, Mapping):
            raise InputError(where, f"must be a mapping of parameter names to values; got {values!r}")
        out = self.defaults()
        for k, v in values.items():
            if k not in self._params:
                raise InputError(f"{where}.{k}", f"unknown parameter; allowed: {', '.join(self._params) or 'none'}")
            out[k] = self._params[k].validate(v, f"{where}.{k}")
        return out

    def describe(self, indent: str = "  ") -> str:
        """A table of the parameters: name, type, default, allowed values and doc (``--help-params``)."""
        lines = []
        for p in self:
            default = "null" if p.default is None else repr(p.default) if isinstance(p.default, str) else str(p.default)
            lines.append(f"{indent}{p.name} ({p.kind}, default {default}): {p.doc} [{p.allowed()}]")
            if p.keys is not None:
                lines.append(p.keys.describe(indent + "    "))
        return "\n".join(lines)


class Configurable:
    """Base of every planner: parameters validated against the class's declared :class:`ParamSet`.

    ``Planner(**values)`` validates ``values`` (unknown names, types, ranges) and sets
    each parameter as an attribute; ``given`` holds the names the caller set.
    Subclasses check relations between parameters in :meth:`check`.
    """

    name: str = ""
    params: ClassVar[ParamSet] = ParamSet()

    if TYPE_CHECKING:  # parameters are attributes set from the declaration
        def __getattr__(self, name: str) -> Any: ...

    def __init__(self, **values: Any):
        config = self.params.validate(values, "planner")
        self.given = frozenset(values)
        self.config = config
        for k, v in config.items():
            setattr(self, k, v)
        self.check()

    def check(self) -> None:
        """Relations between parameters (raise InputError naming ``planner.<name>``)."""

    def __repr__(self) -> str:
        given = ", ".join(f"{k}={self.config[k]!r}" for k in sorted(self.given))
        return f"{type(self).__name__}({given})"


#: the parameters every stochastic planner takes
SEED = Param("seed", "int", None, "random seed; null = the problem's seed (`--seed`)", lo=0, hi=2**32 - 1,
             optional=True)
#: the expansion budget of the grid searches
MAX_EXPANSIONS = Param("max_expansions", "int", None, "stop (status 'limit') after this many expanded voxels; "
                       "null = no limit", lo=1, optional=True)
