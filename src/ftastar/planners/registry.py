"""The planner registry: planners by name, their factories, and whether they are stochastic.

A planner module registers its class with :func:`register`; :func:`make_planner`
builds one by name with validated parameters.  Importing this module does not
import any planner: the first lookup imports the built-in planner modules by name
(:data:`BUILTIN_MODULES`), so the registry depends on no planner and no planner
module on another.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from typing import Any

from ..errors import InputError
from .base import Planner
from .params import ParamSet

_REGISTRY: dict[str, Callable[..., Planner]] = {}


def register(name: str) -> Callable[[type], type]:
    """Class decorator registering a planner class under ``name``."""

    def deco(cls: type) -> type:
        _REGISTRY[name] = cls
        cls.name = name  # type: ignore[attr-defined]
        return cls

    return deco


#: the modules of the built-in planners, imported on the first lookup
BUILTIN_MODULES = (
    "ftastar.planners.astar",
    "ftastar.planners.ft_astar",
    "ftastar.planners.improved_ft_astar",
    "ftastar.planners.rrt",
    "ftastar.planners.aco",
    "ftastar.planners.hybrid_ft_astar",
)


def _load_all() -> None:
    for module in BUILTIN_MODULES:
        importlib.import_module(module)


def planner_names() -> list[str]:
    """Names of the registered planners (OMPL planners are ``ompl:<Name>`` and ``ompl-kino:<Name>`` on top)."""
    _load_all()
    return sorted(_REGISTRY)


def planner_class(name: str) -> Any:
    """The registered class of planner ``name`` (InputError for an unknown name)."""
    _load_all()
    if name not in _REGISTRY:
        raise InputError("planner", f"unknown planner {name!r}; available: {', '.join(sorted(_REGISTRY))}, ompl:<Name>, "
                         "ompl-kino:<Name>")
    return _REGISTRY[name]


def is_stochastic(name: str) -> bool:
    """True when the planner draws random numbers (declares a ``seed``); every OMPL planner does."""
    if name.startswith(("ompl:", "ompl-kino:")):
        return True
    _load_all()
    cls = _REGISTRY.get(name)
    return cls is not None and "seed" in _param_names(cls)


def _param_names(cls: Any) -> list[str]:
    """A planner class's parameter names: its declaration, or (a plain plugin class) its ``__init__``."""
    if isinstance(getattr(cls, "params", None), ParamSet):
        return cls.params.names()
    return [p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "args", "kwargs")]


def _kino_module() -> Any:
    """:mod:`ftastar.planners.ompl_kino`, imported by name like the built-in planners (it uses FT-A*'s
    field parameters, so a direct import would make the registry depend on a planner)."""
    try:
        return importlib.import_module("ftastar.planners.ompl_kino")
    except ImportError:
        raise InputError("planner", "OMPL planners need the optional extra: pip install 'ftastar[ompl]'") from None


def make_planner(name: str, **params: Any) -> Planner:
    """Instantiate a planner by name with keyword parameters.

    Raises
    ------
    InputError
        For an unknown planner, or a parameter that is unknown, of the wrong type or
        out of range (naming ``planner.<parameter>`` and what is allowed).
    """
    if name.startswith("ompl:"):
        try:
            from .ompl_bridge import OMPLPlanner
        except ImportError:
            raise InputError("planner", "OMPL planners need the optional extra: pip install 'ftastar[ompl]'") from None
        return OMPLPlanner(name[5:], **params)
    if name.startswith("ompl-kino:"):
        return _kino_module().OMPLKinoPlanner(name[10:], **params)
    cls = planner_class(name)
    if isinstance(getattr(cls, "params", None), ParamSet):
        return cls(**params)  # declared parameters validate themselves
    # a plain plugin class (registered without a ParamSet): names checked against its __init__
    allowed = _param_names(cls)
    for k in params:
        if k not in allowed:
            raise InputError(f"planner.{k}", f"unknown parameter; allowed: {', '.join(allowed) or 'none'}")
    try:
        return cls(**params)
    except (TypeError, ValueError) as err:
        raise InputError(f"planner ({name})", str(err)) from None


def describe_params(name: str) -> str:
    """The declared parameters of planner ``name`` as text (``ftastar plan --help-params``)."""
    if name.startswith("ompl:"):
        from .ompl_bridge import OMPLPlanner

        OMPLPlanner(name[5:])  # validates the name
        own = ", ".join(OMPLPlanner.planner_settings(name[5:])) or "none"
        return (f"{name} parameters:\n{OMPLPlanner.params.describe()}\n  and the OMPL planner's own settings "
                f"(snake_case of its set<Name> methods): {own}")
    if name.startswith("ompl-kino:"):
        kino = _kino_module()
        kino.OMPLKinoPlanner(name[10:])  # validates the name
        own = ", ".join(kino.OMPLKinoPlanner.planner_settings(name[10:])) or "none"
        return (f"{name}: OMPL planner in the Vana-Owen (Dubins-airplane) state space, objective length + "
                f"lam x safety field\nparameters:\n{kino.OMPLKinoPlanner.params.describe()}\n  and the OMPL "
                f"planner's own settings (snake_case of its set<Name> methods): {own}\n  tested planners: "
                f"{', '.join('ompl-kino:' + t for t in kino.TESTED)} (SST is not in OMPL 2.0.1's geometric bindings)")
    cls = planner_class(name)
    doc = (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
    if isinstance(getattr(cls, "params", None), ParamSet):
        return f"{name}: {doc}\nparameters:\n{cls.params.describe()}"
    return f"{name}: {doc}\nparameters (undeclared plugin, from its __init__): {', '.join(_param_names(cls)) or 'none'}"


def is_builtin(name: str) -> bool:
    """True for planners that ship with ftastar (not registered by a user's or a test's module)."""
    if name.startswith(("ompl:", "ompl-kino:")):
        return True
    _load_all()
    cls = _REGISTRY.get(name)
    return cls is not None and cls.__module__.startswith("ftastar.planners")
