"""Sensor parameters (pydantic, strict): the forward-looking sonar, the altimeter, presets by name.

Angles are degrees, ranges metres, rates hertz; every bad value is an
:class:`~ftastar.errors.InputError` naming ``sensor.<field>`` (or
``altimeter.<field>``) and what is allowed.  The defaults and presets are
described, with their sources, in docs/sensors.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator, model_validator

from ..errors import InputError
from ..formatting import clip_message

#: Largest number of beams (rays) one ping may have.
MAX_BEAMS = 65_536

#: Per field: (lower bound, lower bound allowed, upper bound, upper bound allowed, unit).
_BOUNDS: dict[str, tuple[float, bool, float, bool, str]] = {
    "h_fov_deg": (0.0, False, 360.0, True, "deg"),
    "v_fov_deg": (0.0, False, 180.0, True, "deg"),
    "range_m": (0.0, False, math.inf, False, "m"),
    "ping_rate_hz": (0.0, False, math.inf, False, "Hz"),
    "range_noise_m": (0.0, True, math.inf, False, "m"),
    "range_noise_frac": (0.0, True, 1.0, False, ""),
    "dropout": (0.0, True, 1.0, True, ""),
    "min_range_m": (0.0, True, math.inf, False, "m"),
    "tilt_deg": (-90.0, True, 90.0, True, "deg"),
    "h_beams": (1.0, True, float(MAX_BEAMS), True, "beams"),
    "v_beams": (1.0, True, float(MAX_BEAMS), True, "beams"),
}


def _rule(name: str) -> str:
    lo, lo_ok, hi, _, unit = _BOUNDS[name]
    u = f" {unit}" if unit else ""
    if math.isinf(hi):
        return f"must be {'>=' if lo_ok else '>'} {lo:g}{u}"
    return f"must be between {lo:g} and {hi:g}{u} ({'inclusive' if lo_ok else f'{lo:g} excluded'})"


def _check(name: str, v: Any) -> Any:
    lo, lo_ok, hi, hi_ok, _ = _BOUNDS[name]
    x = float(v)
    ok = math.isfinite(x) and (x >= lo if lo_ok else x > lo) and (x <= hi if hi_ok else x < hi)
    if not ok:
        raise ValueError(f"{_rule(name)} (got {v!r})")
    return v


class _SensorSpec(BaseModel):
    # strict: no strings for numbers, no booleans, no floats for beam counts (integers are floats)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @field_validator("*")
    @classmethod
    def _in_bounds(cls, v: Any, info: Any) -> Any:
        if info.field_name in _BOUNDS:
            return _check(info.field_name, v)
        return v


class SonarSpec(_SensorSpec):
    """A forward-looking multibeam sonar (FLS): its fan, range, rate and error model.

    The beams form an ``h_beams x v_beams`` grid of rays spread evenly edge to edge over
    the fan (a single row or column sits on the fan's axis), fixed in the body frame
    (x forward, y left, z up) and pitched down by ``tilt_deg``.  A real FLS fan is one
    row of beams, each ``v_fov_deg`` tall; a 3D map needs elevation, so several rows
    stand in for the vertical beam width (docs/sensors.md).

    Attributes
    ----------
    h_fov_deg, v_fov_deg : float
        Horizontal (azimuth) and vertical (elevation) field of view, degrees.
    range_m : float
        Maximum range, metres.
    h_beams, v_beams : int
        Rays across and up the fan.
    ping_rate_hz : float
        Pings per second.
    range_noise_m : float
        Standard deviation of the Gaussian range error, metres.
    range_noise_frac : float
        Additional standard deviation as a fraction of the true range.
    dropout : float
        Probability that a beam returns nothing (no information).
    min_range_m : float
        Blanking distance: nearer echoes are not seen (no information), metres.
    tilt_deg : float
        Mount pitch, degrees, positive down (0 = along the body's x axis).
    """

    h_fov_deg: float = 120.0
    v_fov_deg: float = 20.0
    range_m: float = 100.0
    h_beams: int = 64
    v_beams: int = 8
    ping_rate_hz: float = 2.0
    range_noise_m: float = 0.1
    range_noise_frac: float = 0.0
    dropout: float = 0.02
    min_range_m: float = 0.5
    tilt_deg: float = 0.0

    @model_validator(mode="after")
    def _consistent(self) -> SonarSpec:
        if self.min_range_m >= self.range_m:
            raise ValueError(f"min_range_m: must be < range_m = {self.range_m:g} m (got {self.min_range_m:g})")
        if self.h_beams * self.v_beams > MAX_BEAMS:
            raise ValueError(f"h_beams: h_beams x v_beams must be <= {MAX_BEAMS} (got {self.h_beams * self.v_beams})")
        return self

    @property
    def beams(self) -> int:
        """Rays per ping (``h_beams * v_beams``)."""
        return self.h_beams * self.v_beams


class AltimeterSpec(_SensorSpec):
    """A downward range sensor (altimeter or a DVL's range to the bottom).

    Attributes
    ----------
    range_m : float
        Maximum range, metres.
    range_noise_m : float
        Standard deviation of the Gaussian range error, metres.
    range_noise_frac : float
        Additional standard deviation as a fraction of the true range.
    dropout : float
        Probability that a measurement returns nothing.
    ping_rate_hz : float
        Measurements per second.
    """

    range_m: float = 100.0
    range_noise_m: float = 0.05
    range_noise_frac: float = 0.0
    dropout: float = 0.0
    ping_rate_hz: float = 5.0


#: The sonar presets by name (docs/sensors.md gives their sources).
SONAR_PRESETS: dict[str, SonarSpec] = {
    # the typical small-AUV multibeam FLS
    "fls-default": SonarSpec(),
    # a short-range high-resolution imaging FLS (the 130 deg x 20 deg class, run at 50 m)
    "fls-imaging": SonarSpec(h_fov_deg=130.0, v_fov_deg=20.0, range_m=50.0, h_beams=128, v_beams=8,
                             ping_rate_hz=10.0, range_noise_m=0.05, range_noise_frac=0.0, dropout=0.01,
                             min_range_m=0.3, tilt_deg=5.0),
    # a long-range obstacle-avoidance FLS: narrower fan, coarser beams, slower pings
    "fls-long-range": SonarSpec(h_fov_deg=90.0, v_fov_deg=20.0, range_m=200.0, h_beams=48, v_beams=6,
                                ping_rate_hz=1.0, range_noise_m=0.2, range_noise_frac=0.002, dropout=0.05,
                                min_range_m=1.0, tilt_deg=0.0),
    # the default geometry without any error (tests, ablations)
    "perfect": SonarSpec(range_noise_m=0.0, dropout=0.0, min_range_m=0.0),
}


def _input_error(err: ValidationError, prefix: str) -> InputError:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    msg = str(e["msg"]).removeprefix("Value error, ")
    if not loc and ": " in msg:  # a model check names its field first
        loc, msg = msg.split(": ", 1)
    if e["type"] == "extra_forbidden":
        msg = "unknown key; allowed: " + ", ".join(SonarSpec.model_fields if prefix == "sensor"
                                                    else AltimeterSpec.model_fields)
    elif "input" in e and "(got" not in msg and not isinstance(e["input"], dict):
        msg += f" (got {clip_message(repr(e['input']), 80)})"
    return InputError(f"{prefix}.{loc}" if loc else prefix, clip_message(msg))


def sensor_spec(value: Any = None) -> SonarSpec:
    """The :class:`SonarSpec` of a preset name, a mapping, or a spec.

    Parameters
    ----------
    value : str, mapping, SonarSpec or None
        A preset name (:data:`SONAR_PRESETS`); a mapping of fields, optionally with
        ``preset: NAME`` (default ``fls-default``) whose values the other keys override;
        ``None`` means ``fls-default``.

    Returns
    -------
    SonarSpec

    Raises
    ------
    InputError
        ``sensor`` (an unknown preset or a value of the wrong kind) or ``sensor.<field>``
        (a bad value: zero range, zero field of view, zero beams, a probability outside
        [0, 1], ...).
    """
    if value is None:
        return SONAR_PRESETS["fls-default"]
    if isinstance(value, SonarSpec):
        return value
    if isinstance(value, str):
        if value not in SONAR_PRESETS:
            raise InputError("sensor", f"unknown sonar preset {clip_message(repr(value), 80)}; "
                                       f"allowed: {', '.join(SONAR_PRESETS)}")
        return SONAR_PRESETS[value]
    if not isinstance(value, Mapping):
        raise InputError("sensor", f"must be a preset name or a mapping of sonar fields (got {type(value).__name__})")
    fields = dict(value)
    preset = fields.pop("preset", "fls-default")
    if not isinstance(preset, str) or preset not in SONAR_PRESETS:
        raise InputError("sensor.preset", f"unknown sonar preset {clip_message(repr(preset), 80)}; "
                                          f"allowed: {', '.join(SONAR_PRESETS)}")
    base = SONAR_PRESETS[preset].model_dump()
    base.update(fields)
    try:
        return SonarSpec(**base)
    except ValidationError as err:
        raise _input_error(err, "sensor") from None


def altimeter_spec(value: Any = None) -> AltimeterSpec:
    """The :class:`AltimeterSpec` of a mapping of fields (``None``: the defaults).

    Parameters
    ----------
    value : mapping, AltimeterSpec or None

    Raises
    ------
    InputError
        ``altimeter.<field>`` naming a bad value.
    """
    if value is None:
        return AltimeterSpec()
    if isinstance(value, AltimeterSpec):
        return value
    if not isinstance(value, Mapping):
        raise InputError("altimeter", f"must be a mapping of altimeter fields (got {type(value).__name__})")
    try:
        return AltimeterSpec(**dict(value))
    except ValidationError as err:
        raise _input_error(err, "altimeter") from None
