"""The vehicle registry: factories by name, and vehicles built from a scenario's ``vehicle:`` section."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields

from ..errors import InputError
from .guidance import controller_settings
from .model import AUV4DOF
from .px210 import px210


def _px210_full(**overrides) -> AUV4DOF:
    return px210(actuation="full", **overrides)


#: Registry of vehicle factories by name (scenario ``vehicle: {model: ...}``).
VEHICLES: dict[str, Callable[..., AUV4DOF]] = {"px210": px210, "px210_full": _px210_full}

_FACTORY_OPTIONS = ("actuation", "added_mass")


def make_vehicle(name: str = "px210", **overrides) -> AUV4DOF:
    """Build a registered vehicle, with field overrides (e.g. from a scenario's ``vehicle:`` section).

    ``overrides`` keys are :class:`AUV4DOF` field names, plus the factory
    options ``actuation`` ("under"/"full") and ``added_mass`` (bool) of
    :func:`px210`.  Unknown names, unknown keys and invalid values raise
    :class:`~ftastar.errors.InputError` (a ``ValueError``) naming the field.
    """
    if not isinstance(name, str) or name not in VEHICLES:
        raise InputError(
            "vehicle.model", f"unknown vehicle {name!r}; known vehicles: {', '.join(sorted(VEHICLES))}"
        )
    valid = {f.name for f in fields(AUV4DOF)}
    options = {k: overrides.pop(k) for k in list(overrides) if k in _FACTORY_OPTIONS}
    for key in overrides:
        if key not in valid:
            raise InputError(
                f"vehicle.{key}",
                f"unknown vehicle parameter; valid keys: {', '.join(sorted(valid | set(_FACTORY_OPTIONS)))}",
            )
    if options and name == "px210_full" and "actuation" in options:
        raise InputError("vehicle.actuation", "px210_full is always fully actuated; use model px210")
    base = VEHICLES[name](**options)
    return base.with_overrides(**overrides) if overrides else base


def vehicle_from_config(section: dict | None) -> AUV4DOF:
    """Vehicle from a scenario ``vehicle:`` mapping: ``{model: px210, <field>: value, ...}``.

    ``model`` (alias ``name``) selects the registry entry (default ``px210``);
    ``controller`` holds controller settings (checked here, see
    :func:`~ftastar.vehicle.guidance.controller_settings`); every other key is
    passed to :func:`make_vehicle`.
    """
    if section is None:
        return make_vehicle()
    if not isinstance(section, dict):
        raise InputError("vehicle", f"must be a mapping, got {type(section).__name__}")
    cfg = dict(section)
    if "model" in cfg and "name" in cfg:
        raise InputError("vehicle.model", "give either 'model' or 'name', not both")
    model = cfg.pop("model", cfg.pop("name", "px210"))
    controller_settings(cfg.pop("controller", None))  # validated here, used by the track command
    return make_vehicle(model, **cfg)
