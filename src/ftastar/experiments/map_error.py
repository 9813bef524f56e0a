"""Seeded map errors for studies: a prior map made wrong on purpose, beside the real world.

:func:`apply_map_error` takes a scenario whose ``world.obstacles`` are the real world and
returns one whose ``world:`` is the vehicle's prior map -- with a share of the obstacles
dropped (missing from the chart), shifted (charted ``shift_m`` away, horizontally or in 3D)
or scaled (charted ``scale_range`` times their size, about their anchor, see
:mod:`ftastar.world.truth`) -- and whose ``truth:`` holds the real obstacles plus
``unseen_count`` new ones the chart never had, placed on or near the straight start-goal
route (their centre at most ``unseen_near_route_m`` from it, never covering the start or
the goal).  The report (:class:`MapErrorReport`) says what was done;
:func:`ftastar.world.truth.map_errors` recomputes it from the two obstacle lists.

Drawn with ``numpy.random.default_rng(seed)`` (PCG64), coordinates rounded to 1 mm: the same
scenario, spec and seed give the same output, byte for byte, with a given numpy (numpy does
not promise a distribution's stream across releases; the generator's worlds themselves use
Python's :class:`random.Random`).  The start and goal
must stay free (in the vehicle's inflated occupancy) in both maps and, with ``check:
astar`` (the default), A* must cross both the truth and the prior; a draw that fails is
re-drawn from the same stream up to ``max_tries`` times, then refused
(``InputError("map_error", ...)``, exit 2).

Seabed errors (``seabed_bias_m``, ``seabed_noise_m``; a world with ``world.terrain``): the true
seabed is the prior's source heights plus the bias plus seeded Gaussian noise per source node
(no-data and land-fill nodes kept), written as ``.npz`` to ``terrain_out``; the prior keeps its
terrain.  The truth is built on the prior's grid (:func:`ftastar.world.truth.build_truth_world`).
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import InputError
from ..world.truth import obstacle_anchor, scaled_spec, shifted_spec

__all__ = ["UNSEEN_SHAPES", "MapErrorReport", "MapErrorSpec", "apply_map_error", "map_error_spec_from_dict",
           "unseen_route_distance"]

#: the shapes an unseen obstacle may have (drawn uniformly)
UNSEEN_SHAPES = ("sphere", "box", "cylinder", "ellipsoid")
#: draws of one unseen obstacle before the attempt is given up (it kept covering an endpoint)
_UNSEEN_DRAWS = 200


class MapErrorSpec(BaseModel):
    """What is wrong with the prior map (lengths in metres, fractions of the real obstacles)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    drop_fraction: float | None = Field(default=None, ge=0, le=1)
    """Share of the real obstacles missing from the prior (rounded to a count)."""
    drop_count: int | None = Field(default=None, ge=0, le=100_000)
    """Number of real obstacles missing from the prior (instead of ``drop_fraction``)."""
    shift_fraction: float = Field(default=0.0, ge=0, le=1)
    """Share of the real obstacles charted ``shift_m`` away (among those not dropped)."""
    shift_m: float | None = Field(default=None, gt=0, le=1e6)
    """How far a shifted obstacle is charted from its real place, m (needed with ``shift_fraction``)."""
    shift_vertical: bool = False
    """Shift in a random 3D direction (default: a random horizontal one)."""
    scale_fraction: float = Field(default=0.0, ge=0, le=1)
    """Share of the real obstacles charted at another size (among those not dropped)."""
    scale_range: tuple[float, float] = (0.7, 1.3)
    """Range of the charted size over the real size (uniform)."""
    unseen_count: int = Field(default=0, ge=0, le=10_000)
    """New real obstacles the prior never had, on or near the straight start-goal route."""
    unseen_near_route_m: float = Field(default=5.0, ge=0, le=1e6)
    """Largest distance of an unseen obstacle's centre from the start-goal segment, m."""
    unseen_size_range: tuple[float, float] = (2.0, 6.0)
    """Range of an unseen obstacle's half-extent (radius, half side, semi-axis), m."""
    seabed_bias_m: float = Field(default=0.0, ge=-1e4, le=1e4)
    """True seabed elevation minus the prior's, m (positive: the real seabed is shallower than charted)."""
    seabed_noise_m: float = Field(default=0.0, ge=0, le=1e4)
    """Standard deviation of the true seabed's seeded noise about the biased prior, m (per source node)."""
    check: Literal["astar", "endpoints"] = "astar"
    """``astar``: A* must cross the truth and the prior; ``endpoints``: only the endpoints are checked."""
    max_tries: int = Field(default=5, ge=1, le=100)
    """Draws before giving up (each continues the same random stream)."""

    @field_validator("shift_m", "unseen_near_route_m", "seabed_bias_m", "seabed_noise_m", "drop_fraction",
                     "shift_fraction", "scale_fraction")
    @classmethod
    def _finite(cls, v):
        if v is not None and not math.isfinite(v):
            raise ValueError(f"must be finite (got {v})")
        return v

    @field_validator("scale_range", "unseen_size_range")
    @classmethod
    def _range(cls, v):
        lo, hi = v
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise ValueError(f"must be [lo, hi] with 0 < lo <= hi (got {list(v)})")
        return v

    @model_validator(mode="after")
    def _consistent(self):
        if self.drop_fraction is not None and self.drop_count is not None:
            raise ValueError("give drop_fraction or drop_count, not both")
        if self.shift_fraction > 0 and self.shift_m is None:
            raise ValueError(f"shift_fraction={self.shift_fraction:g} needs shift_m (how far, metres, > 0)")
        return self

    def canonical(self) -> dict:
        """All parameters (defaults included) as plain JSON types."""
        return self.model_dump(mode="json")


def map_error_spec_from_dict(d: Any, field: str = "map_error") -> MapErrorSpec:
    """Validate map-error parameters, turning pydantic errors into one-line InputErrors naming the key."""
    if isinstance(d, MapErrorSpec):
        return d
    if d is not None and not isinstance(d, dict):
        raise InputError(field, f"must be a mapping of map-error parameters (got {type(d).__name__})")
    try:
        return MapErrorSpec.model_validate(d or {})
    except ValidationError as err:
        e = err.errors()[0]
        loc = ".".join(str(p) for p in e["loc"])
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"].removeprefix("Value error, ")
        if (e["type"] not in ("extra_forbidden", "missing") and not isinstance(e.get("input"), dict)
                and "(got " not in msg):
            msg += f" (got {e.get('input')!r})"
        raise InputError(f"{field}.{loc}" if loc else field, msg) from None


@dataclass
class MapErrorReport:
    """What :func:`apply_map_error` did (indices are into the returned ``truth.obstacles``)."""

    seed: int
    attempt: int
    spec: dict
    dropped: list[int] = field(default_factory=list)
    shifted: list[dict] = field(default_factory=list)
    """``{index, shift_m}``: the prior's obstacle is the real one moved by ``shift_m`` (prior minus truth)."""
    scaled: list[dict] = field(default_factory=list)
    """``{index, scale}``: the prior's obstacle is the real one scaled by ``scale`` about its anchor."""
    unseen: list[int] = field(default_factory=list)
    n_truth: int = 0
    n_prior: int = 0
    truth_seabed: str | None = None
    """The true seabed file written (seabed errors), else None."""

    def as_dict(self) -> dict:
        """The report as plain JSON types, with the counts."""
        d = asdict(self)
        d.update(n_dropped=len(self.dropped), n_shifted=len(self.shifted), n_scaled=len(self.scaled),
                 n_unseen=len(self.unseen))
        return d

    def summary(self) -> str:
        """One line: what the prior got wrong."""
        sea = self.spec.get("seabed_bias_m") or self.spec.get("seabed_noise_m")
        seabed = (f"; true seabed {self.spec['seabed_bias_m']:+g} m off the prior's, noise "
                  f"{self.spec['seabed_noise_m']:g} m" if sea else "")
        return (f"prior map: {len(self.dropped)} of {self.n_truth - len(self.unseen)} obstacles dropped, "
                f"{len(self.shifted)} shifted, {len(self.scaled)} scaled; {len(self.unseen)} unseen obstacles "
                f"near the route{seabed} (seed {self.seed}, draw {self.attempt})")


# ------------------------------------------------------------------ drawing
def _mm(x: float) -> float:
    v = round(float(x), 3)
    return 0.0 if v == 0 else v


def _rounded(spec: dict) -> dict:
    out: dict[str, Any] = {}
    for k, v in spec.items():
        if isinstance(v, (list, tuple)):
            out[k] = [_mm(x) for x in v]
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[k] = _mm(v)
        else:
            out[k] = v
    return out


def _count(fraction: float | None, n: int) -> int:
    return 0 if not fraction else min(n, int(math.floor(fraction * n + 0.5)))


def _pick(rng: np.random.Generator, pool: list[int], k: int) -> list[int]:
    if k <= 0 or not pool:
        return []
    perm = rng.permutation(len(pool))
    return sorted(pool[int(i)] for i in perm[:k])


def _direction(rng: np.random.Generator, vertical: bool) -> np.ndarray:
    t = rng.random() * 2.0 * math.pi
    if not vertical:
        return np.array([math.cos(t), math.sin(t), 0.0])
    z = rng.random() * 2.0 - 1.0
    r = math.sqrt(max(0.0, 1.0 - z * z))
    return np.array([r * math.cos(t), r * math.sin(t), z])


def _unseen_shape(rng: np.random.Generator, kind: str, c: np.ndarray, lo: float, hi: float) -> dict:
    def h() -> float:
        return lo + (hi - lo) * rng.random()

    if kind == "sphere":
        return {"type": "sphere", "center": [float(v) for v in c], "radius": h()}
    if kind == "box":
        half = np.array([h(), h(), h()])
        return {"type": "box", "min": [float(v) for v in c - half], "max": [float(v) for v in c + half]}
    if kind == "cylinder":  # a mooring-like column through the route's depth
        r, hz = h(), h()
        return {"type": "cylinder", "center": [float(c[0]), float(c[1])], "radius": r,
                "z_min": float(c[2] - hz), "z_max": float(c[2] + hz)}
    return {"type": "ellipsoid", "center": [float(v) for v in c], "radii": [h(), h(), h()]}


def _endpoint_distance(spec: dict, pts: np.ndarray) -> float:
    from ..world.obstacles import obstacle_from_spec

    ob = obstacle_from_spec(spec)
    return float(np.min(ob.signed_distance(pts[:, 0], pts[:, 1], pts[:, 2])))


def _draw_unseen(rng: np.random.Generator, spec: MapErrorSpec, start: np.ndarray, goal: np.ndarray,
                 lo_box: np.ndarray, hi_box: np.ndarray, keep_clear_m: float) -> dict | None:
    ends = np.vstack([start, goal])
    lo, hi = spec.unseen_size_range
    for _ in range(_UNSEEN_DRAWS):
        kind = UNSEEN_SHAPES[int(rng.integers(len(UNSEEN_SHAPES)))]
        u = rng.random()
        off = _direction(rng, True) * spec.unseen_near_route_m * rng.random() ** (1.0 / 3.0)
        c = np.clip(start + u * (goal - start) + off, lo_box, hi_box)
        ob = _rounded(_unseen_shape(rng, kind, c, lo, hi))
        if _endpoint_distance(ob, ends) >= keep_clear_m:
            return ob
    return None


def _keep_clear_m(sc: Any) -> float:
    """How far (metres) an added obstacle must stay from the endpoints: the inflation plus a voxel."""
    from ..pipeline import limits_of, vehicle_from_spec
    from ..world.grid import VoxelGrid
    from ..world.world import inflation_radius

    lim = limits_of(vehicle_from_spec(sc.vehicle), sc.vehicle)
    res = sc.world.resolution_xyz
    grid = VoxelGrid.from_size((max(res) * 2,) * 3, res)
    return inflation_radius(lim.radius_m, sc.vehicle.safety_margin_m, grid, sc.vehicle.conservative_inflation) + max(res)


def _check(sc: Any, which: str, astar: bool) -> str | None:
    """None when the endpoints are free (and A* crosses the world); else why not."""
    from ..pipeline import prepare
    from ..planners import make_planner

    try:
        setup = prepare(sc, max_memory_bytes=None)
    except InputError as err:
        return f"{which}: {err}"
    if astar:
        res = make_planner("astar").plan(setup.problem)
        if not res.found:
            return f"{which}: A* found no path ({res.status}: {res.message})"
    return None


def _truth_seabed(sc: Any, spec: MapErrorSpec, rng: np.random.Generator, terrain_out: Any,
                  base_dir: str | None) -> dict:
    """Write the true seabed (the prior's + bias + noise) to ``terrain_out``; its terrain spec dict."""
    import io
    import zipfile
    from pathlib import Path

    from ..outputs import write_bytes
    from ..world.terrain.readers import read_source

    key = "map_error.seabed_bias_m" if spec.seabed_bias_m else "map_error.seabed_noise_m"
    t = sc.world.terrain
    if t is None:
        raise InputError(key, "needs a world with a seabed (world.terrain); generated obstacle worlds have none")
    if terrain_out is None:
        raise InputError(key, "needs a file to write the true seabed to (terrain_out; the CLI writes it beside --out)")
    src = read_source(t, base_dir)
    if src.crs is not None and not src.geographic:
        raise InputError(key, "seabed errors need a geographic (lat/lon) or plain-metre source, not a projected one")
    vals = np.array(src.values, dtype=np.float64)
    keep = ~np.isfinite(vals)
    if src.fill_value is not None:
        keep |= vals == src.fill_value
    err = np.full(vals.shape, float(spec.seabed_bias_m))
    if spec.seabed_noise_m > 0:
        err += rng.normal(0.0, float(spec.seabed_noise_m), vals.shape)
    vals = np.where(keep, vals, np.round(vals + err, 3))
    coords = {"lat": src.v, "lon": src.u} if src.geographic else {"x_m": src.u, "y_m": src.v}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:  # np.savez's layout, without its clock
        for name, arr in {"elevation": vals.T, **coords}.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(arr, dtype=np.float64), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, member.getvalue())
    out = Path(terrain_out)
    write_bytes(out if out.is_absolute() or base_dir is None else Path(base_dir) / out, buf.getvalue(),
                "map_error.terrain_out")
    return t.model_copy(update={"source": str(terrain_out), "variable": None, "cell_size_m": None}).model_dump(mode="json")


def apply_map_error(scenario_dict: dict, spec: MapErrorSpec | dict, seed: int, terrain_out: Any = None,
                    base_dir: str | None = None) -> tuple[dict, MapErrorReport]:
    """Make the prior map wrong: ``world:`` becomes the prior, ``truth:`` the real obstacles.

    Parameters
    ----------
    scenario_dict : dict
        A scenario in its YAML form whose ``world.obstacles`` are the real world (no ``truth:``).
    spec : MapErrorSpec or dict
        What to get wrong (see :class:`MapErrorSpec`).
    seed : int
        Seed of ``numpy.random.default_rng``.
    terrain_out : path-like, optional
        Where the true seabed is written with seabed errors (``.npz``; relative to ``base_dir``);
        the returned ``truth.terrain.source`` is this path as given.
    base_dir : str, optional
        Directory the scenario's relative data paths (and ``terrain_out``) are resolved against.

    Returns
    -------
    (dict, MapErrorReport)
        The scenario dict with ``world.obstacles`` the prior's and ``truth: {obstacles: ...}``
        the real ones (the input's, then the unseen ones), and what was done.

    Raises
    ------
    InputError
        ``map_error``: the scenario already has a truth, or no draw in ``max_tries`` kept the
        start and goal free in both maps (and the truth and prior solvable);
        ``map_error.<key>``: a bad parameter.
    """
    from ..world.scenario import scenario_from_dict
    from ..world.truth import truth_as_scenario

    spec = map_error_spec_from_dict(spec)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or int(seed) < 0:
        raise InputError("map_error.seed", f"must be an integer >= 0 (got {seed!r})")
    source = os.path.join(base_dir, "scenario.yaml") if base_dir is not None else None  # resolves relative paths
    sc = scenario_from_dict(scenario_dict, source)
    if sc.truth is not None:
        raise InputError("map_error", "the scenario already has a 'truth:' section; give one whose world is the truth")
    truth_obs = [o.model_dump(mode="json") for o in sc.world.obstacles]
    n = len(truth_obs)
    rng = np.random.default_rng(int(seed))
    seabed = (_truth_seabed(sc, spec, rng, terrain_out, base_dir)
              if spec.seabed_bias_m or spec.seabed_noise_m else None)
    keep_clear = _keep_clear_m(sc) if spec.unseen_count else 0.0
    start = np.asarray(sc.start if sc.start is not None else (0.0, 0.0, 0.0), dtype=float)
    goal = np.asarray(sc.goal if sc.goal is not None else (0.0, 0.0, 0.0), dtype=float)
    if spec.unseen_count and (sc.start is None or sc.goal is None):
        raise InputError("map_error.unseen_count", "needs a start and a goal in metres (not lat/lon)")
    w = sc.world
    size = np.asarray(w.size if w.size is not None else (np.inf,) * 3, dtype=float)
    lo_box, hi_box = np.asarray(w.origin, float), np.asarray(w.origin, float) + size
    reason = "no draw"
    for attempt in range(spec.max_tries):
        k_drop = spec.drop_count if spec.drop_count is not None else _count(spec.drop_fraction, n)
        if k_drop > n:
            raise InputError("map_error.drop_count", f"the world has only {n} obstacles (got {k_drop})")
        dropped = _pick(rng, list(range(n)), k_drop)
        gone = set(dropped)
        kept = [i for i in range(n) if i not in gone]
        shifted_i = _pick(rng, kept, _count(spec.shift_fraction, n))
        shifts = {}
        for i in shifted_i:
            assert spec.shift_m is not None  # the spec requires it with a shift fraction
            shifts[i] = [_mm(v) for v in spec.shift_m * _direction(rng, spec.shift_vertical)]
        scaled_i = _pick(rng, kept, _count(spec.scale_fraction, n))
        lo, hi = spec.scale_range
        scales = {i: round(lo + (hi - lo) * rng.random(), 4) for i in scaled_i}
        unseen: list[dict] = []
        for _ in range(spec.unseen_count):
            ob = _draw_unseen(rng, spec, start, goal, lo_box, hi_box, keep_clear)
            if ob is None:
                break
            unseen.append(ob)
        if len(unseen) < spec.unseen_count:
            reason = (f"an unseen obstacle within {spec.unseen_near_route_m:g} m of the route kept covering the start "
                      f"or the goal ({_UNSEEN_DRAWS} draws)")
            continue
        prior = []
        for i in kept:
            ob = truth_obs[i]
            if i in scales:
                ob = scaled_spec(ob, scales[i])
            if i in shifts:
                ob = shifted_spec(ob, shifts[i])
            prior.append(_rounded(ob) if (i in scales or i in shifts) else ob)
        truth_all = truth_obs + unseen
        out = dict(scenario_dict)
        out["world"] = {**dict(scenario_dict["world"]), "obstacles": prior}
        out["truth"] = {"obstacles": truth_all}
        if seabed is not None:
            out["truth"]["terrain"] = seabed
        out_sc = scenario_from_dict(out, sc.source_path)
        astar = spec.check == "astar"
        reason = (_check(truth_as_scenario(out_sc), "the truth", astar)
                  or _check(out_sc, "the prior", astar) or "")
        if reason:
            continue
        report = MapErrorReport(int(seed), attempt, spec.canonical(), dropped,
                                [{"index": i, "shift_m": shifts[i]} for i in shifted_i],
                                [{"index": i, "scale": scales[i]} for i in scaled_i],
                                list(range(n, n + len(unseen))), len(truth_all), len(prior),
                                None if seabed is None else str(terrain_out))
        return out, report
    if seabed is not None and terrain_out is not None:  # the true seabed of a refused draw is not left behind
        p = os.path.join(base_dir, str(terrain_out)) if base_dir is not None else str(terrain_out)
        if os.path.exists(p):
            os.remove(p)
    raise InputError("map_error", f"no draw in {spec.max_tries} kept the start and goal free in the prior and the truth "
                                  f"and both crossable; last: {reason}")


def unseen_route_distance(report: MapErrorReport, truth_obstacles: list, start, goal) -> list[float]:
    """Distances (metres) of the unseen obstacles' centres from the start-goal segment (for checks)."""
    a, b = np.asarray(start, float), np.asarray(goal, float)
    ab = b - a
    out = []
    for i in report.unseen:
        spec = truth_obstacles[i]
        c = obstacle_anchor(spec)
        if spec["type"] == "cylinder":
            c = c + np.array([0.0, 0.0, 0.5 * (spec["z_max"] - spec["z_min"])])
        t = float(np.clip(np.dot(c - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
        out.append(float(np.linalg.norm(c - (a + t * ab))))
    return out

