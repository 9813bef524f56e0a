"""The planner registry: planners by name, their factories, and whether they are stochastic.

A planner module registers its class with :func:`register`; :func:`make_planner`
builds one by name with validated parameters.  Importing this module does not
import any planner; the first lookup imports them all (:mod:`ftastar.planners._load_all`).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from ..errors import InputError
from .base import Planner

_REGISTRY: dict[str, Callable[..., Planner]] = {}


def register(name: str) -> Callable[[type], type]:
    """Class decorator registering a planner class under ``name``."""

    def deco(cls: type) -> type:
        _REGISTRY[name] = cls
        cls.name = name  # type: ignore[attr-defined]
        return cls

    return deco


def _load_all() -> None:
    from . import _load_all  # noqa: F401  (imports every planner module)


def planner_names() -> list[str]:
    """Names of the registered planners (OMPL planners are ``ompl:<Name>`` on top)."""
    _load_all()
    return sorted(_REGISTRY)


def planner_class(name: str) -> Any:
    """The registered class of planner ``name`` (InputError for an unknown name)."""
    _load_all()
    if name not in _REGISTRY:
        raise InputError("planner", f"unknown planner {name!r}; available: {', '.join(sorted(_REGISTRY))}, ompl:<Name>")
    return _REGISTRY[name]


def is_stochastic(name: str) -> bool:
    """True when the planner draws random numbers (takes a ``seed``); every OMPL planner does."""
    if name.startswith("ompl:"):
        return True
    _load_all()
    cls = _REGISTRY.get(name)
    return cls is not None and "seed" in inspect.signature(cls.__init__).parameters


def make_planner(name: str, **params: Any) -> Planner:
    """Instantiate a planner by name with keyword parameters (validated)."""
    if name.startswith("ompl:"):
        try:
            from .ompl_bridge import OMPLPlanner
        except ImportError:
            raise InputError("planner", "OMPL planners need the optional extra: pip install 'ftastar[ompl]'") from None
        try:
            return OMPLPlanner(name[5:], **params)
        except (TypeError, ValueError) as err:
            raise InputError(f"planner ({name})", str(err)) from None
    cls = planner_class(name)
    sig = inspect.signature(cls.__init__)
    allowed = [p for p in sig.parameters if p != "self"]
    for k in params:
        if k not in allowed:
            raise InputError(f"planner.{k}", f"unknown parameter for {name!r}; allowed: {', '.join(allowed) or 'none'}")
    try:
        return cls(**params)
    except (TypeError, ValueError) as err:
        raise InputError(f"planner ({name})", str(err)) from None


def is_builtin(name: str) -> bool:
    """True for planners that ship with ftastar (not registered by a user's or a test's module)."""
    if name.startswith("ompl:"):
        return True
    _load_all()
    cls = _REGISTRY.get(name)
    return cls is not None and cls.__module__.startswith("ftastar.planners")
