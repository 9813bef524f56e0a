"""What the OMPL planners share: the optional import, compiled state lookups, seeding, setting names.

Used by :mod:`ftastar.planners.ompl_bridge` (geometric planners in R^3) and
:mod:`ftastar.planners.ompl_kino` (the Dubins-airplane state space).  OMPL calls the
compiled lookups from Python once per state: they take the occupancy's fields
(``*world.occupancy``), which numba types in C, and rebuild the Occupancy inside (a
NamedTuple argument costs ~3 us per call).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from ..errors import InputError
from ..numba_cache import key_cache_on_sources
from ..world.validity import FieldView, Occupancy, block_of, field_at_block, inside, needed_blocks
from ..world.validity import point_free as _point_free

# kernels here inline compiled functions of these files: an edit to any of them recompiles them all
key_cache_on_sources(__file__, ("aco.py", "ompl_bridge.py", "ompl_common.py", "rrt.py", "../world/validity.py"))

try:  # pragma: no cover - exercised only when the extra is installed
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    HAVE_OMPL = True
except ImportError:  # pragma: no cover
    ob = og = ou = None
    HAVE_OMPL = False


@njit(cache=True)
def state_free(slot, data, shape, origin, res, block, nblocks, x, y, z):
    """True if the voxel of (x, y, z) (metres) is free in the occupancy given by its fields."""
    return _point_free(Occupancy(slot, data, shape, origin, res, block, nblocks), x, y, z)


@njit(cache=True)
def field_value(slot, data, shape, origin, res, block, nblocks, fslot, fdata, fneed, x, y, z):
    """A :class:`FieldView`'s value in the voxel of (x, y, z) (outside the grid: 0).

    An unfilled block reads 0 and is recorded in ``fneed`` (``fneed[0] > 0`` after the
    call): the caller fills it and asks again (:class:`FieldLookup`).
    """
    occ = Occupancy(slot, data, shape, origin, res, block, nblocks)
    i = int(np.floor((x - origin[0]) / res[0]))
    j = int(np.floor((y - origin[1]) / res[1]))
    k = int(np.floor((z - origin[2]) / res[2]))
    if not inside(occ, i, j, k):
        return 0.0
    b, loc = block_of(occ, i + 1, j + 1, k + 1)
    return float(field_at_block(FieldView(fslot, fdata, fneed), block[0] * block[1] * block[2], b, loc))


@njit(cache=True)
def field_mean_on_segment(slot, data, shape, origin, res, block, nblocks, fslot, fdata, fneed,
                          ax, ay, az, bx, by, bz, step):
    """Mean of a :class:`FieldView` over points every <= ``step`` metres on the segment a -> b (ends included)."""
    d = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    n = max(1, int(math.ceil(d / step)))
    acc = 0.0
    for m in range(n + 1):
        t = m / n
        acc += field_value(slot, data, shape, origin, res, block, nblocks, fslot, fdata, fneed,
                           ax + t * (bx - ax), ay + t * (by - ay), az + t * (bz - az))
    return acc / (n + 1)


# typed handles for the annotated callers below (mypy does not see through numba's Dispatcher)
_state_free_c: Callable[..., bool] = state_free
_field_value_c: Callable[..., float] = field_value
_field_mean_c: Callable[..., float] = field_mean_on_segment


class FieldLookup:
    """``lookup(x, y, z)``: a :class:`~ftastar.fields.safety.SafetyField`'s value at a point, compiled.

    Blocks the field has not filled yet are filled on first use (exactly as the
    field's own ``at`` would), so the value equals ``field.at(world, [(x, y, z)])``.
    """

    def __init__(self, world: Any, field: Any):
        self._occ = tuple(world.occupancy)
        self._field = field
        self._view = field.view()
        self.fills = 0

    def __call__(self, x: float, y: float, z: float) -> float:
        v = self._view
        val = _field_value_c(*self._occ, v.slot, v.data, v.need, x, y, z)
        if v.need[0] > 0:
            self._field.fill_blocks(needed_blocks(v))
            self.fills += 1
            self._view = v = self._field.view()
            val = _field_value_c(*self._occ, v.slot, v.data, v.need, x, y, z)
        return val

    def segment_mean(self, a: Any, b: Any, step_m: float = 0.5) -> float:
        """Mean value over points every <= ``step_m`` on the segment a -> b (metres; ends included)."""
        v = self._view
        args = (float(a[0]), float(a[1]), float(a[2]), float(b[0]), float(b[1]), float(b[2]), float(step_m))
        val = _field_mean_c(*self._occ, v.slot, v.data, v.need, *args)
        if v.need[0] > 0:
            self._field.fill_blocks(needed_blocks(v))
            self.fills += 1
            self._view = v = self._field.view()
            val = _field_mean_c(*self._occ, v.slot, v.data, v.need, *args)
        return val


def state_checker(world: Any) -> Callable[[Any], bool]:
    """``ok(state)``: is the voxel of the state's first three coordinates free (outside = no)."""
    occ = tuple(world.occupancy)

    def ok(s: Any) -> bool:
        return _state_free_c(*occ, s[0], s[1], s[2])

    return ok


def available_planners() -> list[str]:
    """Names of the OMPL geometric planners (subclasses of ``ompl.base.Planner`` in ``ompl.geometric``)."""
    if not HAVE_OMPL:
        return []
    out = []
    for n in dir(og):
        c = getattr(og, n)
        if isinstance(c, type) and issubclass(c, ob.Planner):
            out.append(n)
    return sorted(out)


_SEED_STATE = {"seeded": False}


def seed_once(seed: int | None) -> bool:
    """Seed OMPL's global RNG if no random number was drawn yet in this process.

    OMPL ignores (and complains about) ``RNG.setSeed`` once sampling has started,
    so only the first OMPL plan of a process is seeded.  Returns whether it was.
    """
    if seed is None or _SEED_STATE["seeded"]:
        return False
    _SEED_STATE["seeded"] = True
    ou.RNG.setSeed(int(seed) + 1)  # OMPL reserves seed 0 for "unset"
    return True


def snake(name: str) -> str:
    """``CamelCase`` -> ``camel_case`` (an OMPL ``set<Name>`` method's parameter name)."""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def camel(name: str) -> str:
    """``snake_case`` -> ``SnakeCase`` (the ``set<Name>`` method of a parameter)."""
    return "".join(part[:1].upper() + part[1:] for part in name.split("_"))


def planner_settings(cls: Any, skip: tuple[str, ...] = ()) -> list[str]:
    """The snake_case names of an OMPL planner class's own settings (its ``set<Name>`` methods)."""
    hidden = ("setName", "setProblemDefinition", "setup", "setRange", "setProjectionEvaluator", *skip)
    return sorted(snake(m[3:]) for m in dir(cls) if m.startswith("set") and m not in hidden)


def split_settings(planner_name: str, values: dict[str, Any], declared: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """(our declared parameters, ``{"set<Name>": value}`` of the OMPL planner's own settings).

    Raises InputError naming ``planner.<key>`` for a key that is neither.
    """
    allowed = planner_settings(getattr(og, planner_name))
    own = {k: v for k, v in values.items() if k in declared}
    setters = {}
    for k, v in values.items():
        if k in declared:
            continue
        if k not in allowed:
            raise InputError(f"planner.{k}", f"unknown parameter for OMPL planner {planner_name}; allowed: "
                             f"{', '.join(allowed) or 'none'} (plus {', '.join(declared.names())})")
        setters["set" + camel(k)] = v
    return own, setters


def apply_settings(planner: Any, planner_name: str, setters: dict[str, Any]) -> None:
    """Call each ``set<Name>(value)`` on an OMPL planner (InputError naming the setting on a bad value)."""
    for meth, v in setters.items():
        try:
            getattr(planner, meth)(v)
        except TypeError as err:
            raise InputError(f"planner.{snake(meth[3:])}", f"bad value {v!r} for {planner_name}.{meth} ({err})") from None


def check_range(cls: Any, planner_name: str, range_m: float | None) -> None:
    """Refuse a steering range for an OMPL planner that has none (InputError naming ``planner.range_m``)."""
    if range_m is not None and not hasattr(cls, "setRange"):
        raise InputError("planner.range_m", f"OMPL planner {planner_name} has no steering range (setRange); "
                         "leave range_m null")


def solve_timed(planner: Any, planner_name: str, setters: dict[str, Any], pdef: Any, si: Any,
                max_time_s: float, range_m: float | None = None) -> tuple[str, float, int]:
    """Configure (range, own settings, problem), set up and solve an OMPL planner on a time budget.

    Returns the status text, the solve time (s) and the number of vertices of its planner data.
    """
    if range_m is not None:
        planner.setRange(float(range_m))
    apply_settings(planner, planner_name, setters)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    status = planner.solve(float(max_time_s))
    search_time = time.perf_counter() - t0
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    return status_string(status), search_time, int(pd.numVertices())


def box_bounds(grid: Any) -> Any:
    """``RealVectorBounds(3)`` of the world box, the upper faces excluded (they belong to no voxel)."""
    bounds = ob.RealVectorBounds(3)
    lo, hi = grid.origin, grid.upper_m
    for a in range(3):
        bounds.setLow(a, float(lo[a]))
        bounds.setHigh(a, float(np.nextafter(hi[a], lo[a])))
    return bounds


def status_string(status: Any) -> str:
    """An OMPL ``PlannerStatus`` as text (``Exact solution``, ``Timeout``, ...)."""
    return str(status.asString() if hasattr(status, "asString") else status)


def finite_or_none(x: float) -> float | None:
    """``x`` if finite, else None (OMPL reports infinite costs for unsolved problems)."""
    return x if math.isfinite(x) else None
