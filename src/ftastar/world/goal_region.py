"""Goal regions: the ``goal_region:`` scenario key, the region value object and its voxels.

A scenario may name a region instead of a goal point (issue #16): a sphere, an
axis-aligned box, or a polygon extruded over a height band -- in local metres
(``xy`` + ``z``) or in latitude/longitude with a depth band (``latlon`` +
``depth``, needs the world's geographic frame).  :func:`goal_region_of` turns the
scenario's spec into a :class:`GoalRegion` in the world's local frame;
:func:`goal_voxels` is the set of free voxels (inflated map) whose centre lies
inside it -- the grid planners' goal set -- and :func:`representative_point` the
one point older code plans to (the free region voxel centre nearest the start).

Geometry is vectorised numpy: the even-odd rule for point-in-polygon and exact
point-segment distances for the polygon's boundary (docs/goal-regions.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import AliasChoices, BaseModel, ConfigDict, Field, field_validator, model_validator

from ..errors import InputError
from ..formatting import fmt_point

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]

#: points tested against a polygon's edges per numpy pass (bounds the (points x edges) temporaries)
_CHUNK = 1 << 17


# ------------------------------------------------------------------ polygon geometry
def _orient(ax, ay, bx, by, cx, cy):
    return np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))


def _on_segment(ax, ay, bx, by, cx, cy):
    """c (collinear with a-b) lies within the bounding box of a-b."""
    return ((np.minimum(ax, bx) <= cx) & (cx <= np.maximum(ax, bx))
            & (np.minimum(ay, by) <= cy) & (cy <= np.maximum(ay, by)))


def polygon_problem(xy: np.ndarray) -> str | None:
    """Why ``xy`` (n, 2) is not a simple polygon (None when it is one).

    Needs >= 3 distinct vertices, finite coordinates, a non-zero area and no two
    non-adjacent edges that touch or cross (self-intersection).
    """
    P = np.asarray(xy, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 2:
        return f"must be a list of [x, y] pairs (got shape {P.shape})"
    if not np.all(np.isfinite(P)):
        return "must contain finite coordinates"
    if len(P) < 3:
        return f"a polygon needs at least 3 vertices (got {len(P)})"
    n = len(P)
    Q = np.roll(P, -1, axis=0)
    if np.any(np.all(P == Q, axis=1)):
        return "has two equal consecutive vertices"
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # the first and the last edge share vertex 0
    i, j = i[keep], j[keep]
    if len(i):
        ax, ay, bx, by = P[i, 0], P[i, 1], Q[i, 0], Q[i, 1]
        cx, cy, dx, dy = P[j, 0], P[j, 1], Q[j, 0], Q[j, 1]
        o1 = _orient(ax, ay, bx, by, cx, cy)
        o2 = _orient(ax, ay, bx, by, dx, dy)
        o3 = _orient(cx, cy, dx, dy, ax, ay)
        o4 = _orient(cx, cy, dx, dy, bx, by)
        hit = (o1 != o2) & (o3 != o4) & (o1 * o2 <= 0) & (o3 * o4 <= 0)
        hit &= ~((o1 == 0) & (o2 == 0))  # collinear pairs are decided below
        hit |= (o1 == 0) & _on_segment(ax, ay, bx, by, cx, cy)
        hit |= (o2 == 0) & _on_segment(ax, ay, bx, by, dx, dy)
        hit |= (o3 == 0) & _on_segment(cx, cy, dx, dy, ax, ay)
        hit |= (o4 == 0) & _on_segment(cx, cy, dx, dy, bx, by)
        if np.any(hit):
            k = int(np.flatnonzero(hit)[0])
            return f"is self-intersecting (edge {int(i[k])} meets edge {int(j[k])})"
    area = 0.5 * float(np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]))
    if area == 0.0:
        return "has zero area (its vertices are collinear)"
    return None


def points_in_polygon(xy: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule: True where a point (K, 2) lies inside the polygon (n, 2) (vectorised)."""
    pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    P = np.asarray(poly, dtype=np.float64)
    Q = np.roll(P, -1, axis=0)
    out = np.empty(len(pts), dtype=bool)
    for a in range(0, len(pts), _CHUNK):
        px = pts[a:a + _CHUNK, 0:1]
        py = pts[a:a + _CHUNK, 1:2]
        straddle = (P[:, 1] > py) != (Q[:, 1] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = P[:, 0] + (py - P[:, 1]) * (Q[:, 0] - P[:, 0]) / (Q[:, 1] - P[:, 1])
        out[a:a + _CHUNK] = (np.count_nonzero(straddle & (px < xc), axis=1) % 2) == 1
    return out


def polygon_boundary_distance(xy: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance (metres) of each point (K, 2) to the polygon's boundary: min over its edges (vectorised)."""
    pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    P = np.asarray(poly, dtype=np.float64)
    E = np.roll(P, -1, axis=0) - P
    L2 = np.maximum((E**2).sum(1), 1e-300)
    out = np.empty(len(pts))
    for a in range(0, len(pts), _CHUNK):
        c = pts[a:a + _CHUNK, None, :] - P[None]
        t = np.clip((c * E[None]).sum(-1) / L2, 0.0, 1.0)
        d = c - t[..., None] * E[None]
        out[a:a + _CHUNK] = np.sqrt((d**2).sum(-1).min(axis=1))
    return out


# ------------------------------------------------------------------ the scenario key
class GoalRegionSpec(BaseModel):
    """The ``goal_region:`` key: ``type`` is ``sphere`` (``centre``, ``radius``), ``box``
    (``min``, ``max``) or ``polygon`` (``xy`` + ``z: [z_min, z_max]`` in local metres, or
    ``latlon: [[lat, lon], ...]`` degrees + ``depth: [d_min, d_max]`` metres positive down)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)
    type: Literal["sphere", "box", "polygon"]
    centre: Vec3 | None = Field(default=None, validation_alias=AliasChoices("centre", "center"))
    radius: float | None = None
    min: Vec3 | None = None
    max: Vec3 | None = None
    xy: list[Vec2] | None = None
    z: Vec2 | None = None
    latlon: list[Vec2] | None = None
    depth: Vec2 | None = None

    @field_validator("centre", "min", "max", "z", "depth")
    @classmethod
    def _finite(cls, v):
        if v is not None and not all(math.isfinite(float(x)) for x in v):
            raise ValueError("must be finite numbers")
        return v

    @field_validator("radius")
    @classmethod
    def _radius(cls, v):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ValueError("must be a finite radius in metres > 0")
        return v

    @field_validator("z", "depth")
    @classmethod
    def _band(cls, v):
        if v is not None and not v[0] < v[1]:
            raise ValueError("is an empty band: give [low, high] with low < high")
        return v

    @field_validator("xy", "latlon")
    @classmethod
    def _polygon(cls, v):
        if v is not None:
            why = polygon_problem(np.asarray(v, dtype=np.float64).reshape(-1, 2))
            if why is not None:
                raise ValueError(why)
        return v

    @model_validator(mode="after")
    def _keys(self):
        need = {"sphere": ("centre", "radius"), "box": ("min", "max")}
        if self.type == "polygon":
            if (self.xy is None) == (self.latlon is None):
                raise ValueError("a polygon needs either 'xy' (+ 'z', metres) or 'latlon' (+ 'depth'), not both")
            need["polygon"] = ("xy", "z") if self.xy is not None else ("latlon", "depth")
        given = {k for k in ("centre", "radius", "min", "max", "xy", "z", "latlon", "depth")
                 if getattr(self, k) is not None}
        missing = [k for k in need[self.type] if k not in given]
        if missing:
            raise ValueError(f"a {self.type} needs '{missing[0]}'")
        extra = sorted(given - set(need[self.type]))
        if extra:
            raise ValueError(f"'{extra[0]}' is not a key of a {self.type} (it takes {', '.join(need[self.type])})")
        if self.type == "box":
            assert self.min is not None and self.max is not None
            if any(hi <= lo for lo, hi in zip(self.min, self.max)):
                raise ValueError(f"an inverted or empty box: every 'min' must be < 'max' (got min {list(self.min)}, "
                                 f"max {list(self.max)})")
        return self


# ------------------------------------------------------------------ the value object
@dataclass(frozen=True)
class GoalRegion:
    """A goal region in the world's local frame (metres, z up).

    ``kind`` is ``"sphere"`` (``centre_m``, ``radius_m``), ``"box"`` (``lo_m``, ``hi_m``) or
    ``"prism"`` (a simple polygon ``polygon_xy`` (n, 2) over ``z`` in ``[lo_m[2], hi_m[2]]``).
    ``spec`` is the scenario's own spec (``to_spec``), e.g. the lat/lon polygon it came from.
    """

    kind: str
    lo_m: np.ndarray
    hi_m: np.ndarray
    centre_m: np.ndarray
    radius_m: float = 0.0
    polygon_xy: np.ndarray | None = None
    spec: dict | None = None

    # ---- constructors
    @staticmethod
    def sphere(centre_m, radius_m: float) -> GoalRegion:
        """A ball of ``radius_m`` (metres) round ``centre_m``."""
        c = np.asarray(centre_m, dtype=np.float64).reshape(3)
        r = float(radius_m)
        return GoalRegion("sphere", c - r, c + r, c, r, None,
                          {"type": "sphere", "centre": c.tolist(), "radius": r})

    @staticmethod
    def box(lo_m, hi_m) -> GoalRegion:
        """The axis-aligned box ``[lo_m, hi_m]`` (metres)."""
        lo = np.asarray(lo_m, dtype=np.float64).reshape(3)
        hi = np.asarray(hi_m, dtype=np.float64).reshape(3)
        return GoalRegion("box", lo, hi, 0.5 * (lo + hi), 0.0, None,
                          {"type": "box", "min": lo.tolist(), "max": hi.tolist()})

    @staticmethod
    def prism(polygon_xy, z_min_m: float, z_max_m: float, spec: dict | None = None) -> GoalRegion:
        """The simple polygon ``polygon_xy`` (n, 2, metres) extruded over ``[z_min_m, z_max_m]``."""
        P = np.asarray(polygon_xy, dtype=np.float64).reshape(-1, 2)
        lo = np.array([P[:, 0].min(), P[:, 1].min(), float(z_min_m)])
        hi = np.array([P[:, 0].max(), P[:, 1].max(), float(z_max_m)])
        Q = np.roll(P, -1, axis=0)
        cross = P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]
        a = 0.5 * cross.sum()
        cxy = ((P + Q) * cross[:, None]).sum(0) / (6.0 * a)  # the area centroid
        c = np.array([cxy[0], cxy[1], 0.5 * (lo[2] + hi[2])])
        spec = spec or {"type": "polygon", "xy": P.tolist(), "z": [float(z_min_m), float(z_max_m)]}
        return GoalRegion("prism", lo, hi, c, 0.0, P, spec)

    # ---- geometry
    @property
    def centre(self) -> np.ndarray:
        """The region's centre (sphere centre, box centre, polygon area centroid at mid-band), metres."""
        return self.centre_m.copy()

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi): the axis-aligned bounding box, metres."""
        return self.lo_m.copy(), self.hi_m.copy()

    def contains(self, points_m) -> np.ndarray:
        """True where a point (K, 3) (or one point (3,)) lies inside the region, boundary included."""
        P = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
        if self.kind == "sphere":
            return ((P - self.centre_m) ** 2).sum(1) <= self.radius_m**2
        inbox = np.all((self.lo_m <= P) & (self.hi_m >= P), axis=1)
        if self.kind == "box":
            return inbox
        assert self.polygon_xy is not None
        out = inbox.copy()
        if out.any():
            idx = np.flatnonzero(out)
            xy = P[idx, :2]
            out[idx] = points_in_polygon(xy, self.polygon_xy) | (polygon_boundary_distance(xy, self.polygon_xy) == 0)
        return out

    def distance(self, points_m) -> np.ndarray:
        """Exact Euclidean distance (metres) of each point (K, 3) to the region, 0 inside."""
        P = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
        if self.kind == "sphere":
            return np.maximum(np.sqrt(((P - self.centre_m) ** 2).sum(1)) - self.radius_m, 0.0)
        if self.kind == "box":
            d = np.maximum(np.maximum(self.lo_m - P, P - self.hi_m), 0.0)
            return np.sqrt((d**2).sum(1))
        assert self.polygon_xy is not None
        # a right prism is the product polygon x [z0, z1]: d^2 = d_polygon(xy)^2 + d_band(z)^2
        dh = polygon_boundary_distance(P[:, :2], self.polygon_xy)
        dh[points_in_polygon(P[:, :2], self.polygon_xy)] = 0.0
        dz = np.maximum(np.maximum(self.lo_m[2] - P[:, 2], P[:, 2] - self.hi_m[2]), 0.0)
        return np.sqrt(dh * dh + dz * dz)

    def depth_inside(self, points_m) -> np.ndarray:
        """Distance (metres) of each point to the region's boundary when inside, 0 outside."""
        P = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
        inside = self.contains(P)
        if self.kind == "sphere":
            d = self.radius_m - np.sqrt(((P - self.centre_m) ** 2).sum(1))
        elif self.kind == "box":
            d = np.minimum(P - self.lo_m, self.hi_m - P).min(1)
        else:
            assert self.polygon_xy is not None
            dz = np.minimum(P[:, 2] - self.lo_m[2], self.hi_m[2] - P[:, 2])
            d = np.minimum(polygon_boundary_distance(P[:, :2], self.polygon_xy), dz)
        return np.where(inside, np.maximum(d, 0.0), 0.0)

    def describe(self) -> str:
        """One line: the kind and its numbers (metres)."""
        if self.kind == "sphere":
            return f"sphere of radius {self.radius_m:g} m round {fmt_point(self.centre_m)}"
        if self.kind == "box":
            return f"box {fmt_point(self.lo_m)}..{fmt_point(self.hi_m)}"
        assert self.polygon_xy is not None
        return (f"polygon of {len(self.polygon_xy)} vertices over x {self.lo_m[0]:g}..{self.hi_m[0]:g}, "
                f"y {self.lo_m[1]:g}..{self.hi_m[1]:g} m, z {self.lo_m[2]:g}..{self.hi_m[2]:g} m")

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (V, 3, metres) and triangles (T, 3) of the region's surface, for drawing.

        The mesh of the obstacle primitive of the same shape (a sphere, a box, a polygon prism).
        """
        from .geo_obstacles import PolygonPrism
        from .obstacles import Box, Sphere

        if self.kind == "sphere":
            return Sphere(tuple(self.centre_m.tolist()), self.radius_m).mesh()
        if self.kind == "box":
            return Box(tuple(self.lo_m.tolist()), tuple(self.hi_m.tolist())).mesh()
        assert self.polygon_xy is not None
        return PolygonPrism((self.polygon_xy,), float(self.lo_m[2]), float(self.hi_m[2])).mesh()

    def to_spec(self) -> dict:
        """The scenario spec this region came from (JSON-able)."""
        return dict(self.spec or {})

    def voxel_mask(self, grid: Any, lo, hi) -> np.ndarray:
        """Voxels ``lo <= ijk < hi`` (index box) whose centre lies inside: bool array of shape ``hi - lo``."""
        lo = np.asarray(lo, dtype=np.int64).reshape(3)
        hi = np.asarray(hi, dtype=np.int64).reshape(3)
        axes = [np.asarray(grid.origin[a], float) + (np.arange(lo[a], hi[a]) + 0.5) * float(grid.resolution[a])
                for a in range(3)]
        X, Y, Z = axes
        if self.kind == "sphere":
            c = self.centre_m
            d2 = ((X - c[0]) ** 2)[:, None, None] + ((Y - c[1]) ** 2)[None, :, None] + ((Z - c[2]) ** 2)[None, None, :]
            return d2 <= self.radius_m**2
        inx = (self.lo_m[0] <= X) & (self.hi_m[0] >= X)
        iny = (self.lo_m[1] <= Y) & (self.hi_m[1] >= Y)
        inz = (self.lo_m[2] <= Z) & (self.hi_m[2] >= Z)
        if self.kind == "box":
            return inx[:, None, None] & iny[None, :, None] & inz[None, None, :]
        XX, YY = np.meshgrid(X, Y, indexing="ij")
        xy = np.column_stack([XX.ravel(), YY.ravel()])
        flat = self.contains(np.column_stack([xy, np.full(len(xy), 0.5 * (self.lo_m[2] + self.hi_m[2]))]))
        return flat.reshape(len(X), len(Y))[:, :, None] & inz[None, None, :]

    def voxel_box(self, grid: Any) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) voxel index box (``lo`` inclusive, ``hi`` exclusive) of the voxels whose centre may be inside,
        clipped to the grid (``hi <= lo`` on some axis when the region misses every voxel centre)."""
        o = np.asarray(grid.origin, float)
        r = np.asarray(grid.resolution, float)
        n = np.asarray(grid.shape, dtype=np.int64)
        lo = np.ceil((self.lo_m - o) / r - 0.5).astype(np.int64)
        hi = np.floor((self.hi_m - o) / r - 0.5).astype(np.int64) + 1
        return np.clip(lo, 0, n), np.clip(hi, 0, n)


# ------------------------------------------------------------------ scenario -> region -> voxels
def latlon_to_local(world: Any, lat, lon, field_: str) -> tuple[np.ndarray, np.ndarray]:
    """(lat, lon) degrees -> local (x, y) metres in the world's geographic frame, else InputError naming ``field_``."""
    # seam: the lead switches this to world/frames.py's LocalFrame once it lands
    terrain = getattr(world, "terrain", None)
    bathy = getattr(terrain, "bathy", None)
    if bathy is None or not bathy.has_latlon:
        raise InputError(field_, "a lat/lon polygon needs the world's geographic frame (a terrain with a CRS); "
                                 "this world has none: give the polygon in local metres ('xy' + 'z')")
    x, y = bathy.from_latlon(np.asarray(lat, float), np.asarray(lon, float), field_)
    return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)


def region_from_spec(spec: GoalRegionSpec, world: Any = None) -> GoalRegion:
    """The :class:`GoalRegion` of a validated spec (``world`` is needed for a lat/lon polygon)."""
    raw = spec.model_dump(exclude_none=True, by_alias=False)
    if spec.type == "sphere":
        assert spec.centre is not None and spec.radius is not None
        return GoalRegion.sphere(spec.centre, spec.radius)
    if spec.type == "box":
        return GoalRegion.box(spec.min, spec.max)
    if spec.xy is not None:
        assert spec.z is not None
        return GoalRegion.prism(np.asarray(spec.xy, float), spec.z[0], spec.z[1], raw)
    assert spec.latlon is not None and spec.depth is not None
    ll = np.asarray(spec.latlon, dtype=np.float64)
    x, y = latlon_to_local(world, ll[:, 0], ll[:, 1], "goal_region.latlon")
    xy = np.column_stack([x, y])
    why = polygon_problem(xy)
    if why is not None:  # pragma: no cover - a projection keeps a simple polygon simple at these scales
        raise InputError("goal_region.latlon", f"in the local frame the polygon {why}")
    return GoalRegion.prism(xy, -spec.depth[1], -spec.depth[0], raw)


def goal_region_of(scenario: Any, world: Any) -> GoalRegion | None:
    """The scenario's goal region in the world's local frame, or None for a point goal.

    Raises InputError (field ``goal_region``) when the region contains no voxel centre
    of the world or no free one (the inflated map): see :func:`goal_voxels`.
    """
    spec = getattr(scenario, "goal_region", None)
    if spec is None:
        return None
    region = region_from_spec(spec, world)
    goal_voxels(world, region)  # refuse a region outside the world or inside obstacles now
    return region


@dataclass(frozen=True)
class GoalVoxels:
    """The grid planners' goal set: free voxels (inflated map) whose centre lies inside a region.

    ``lo`` (3,) is the voxel index of ``mask[0, 0, 0]``; ``mask`` (bool, a box of voxels) marks the goal voxels.
    """

    lo: np.ndarray
    mask: np.ndarray

    @property
    def count(self) -> int:
        """Number of goal voxels."""
        return int(np.count_nonzero(self.mask))

    def voxels(self) -> np.ndarray:
        """(K, 3) voxel indices of the goal voxels."""
        return np.argwhere(self.mask) + self.lo


def goal_voxels(world: Any, region: GoalRegion) -> GoalVoxels:
    """The free voxels of ``world`` whose centre lies inside ``region``.

    Raises
    ------
    InputError
        ``goal_region``: the region lies outside the world (no voxel centre inside it), or every
        voxel in it is blocked in the inflated map.
    """
    grid = world.grid
    lo, hi = region.voxel_box(grid)
    where = f"the goal region ({region.describe()})"
    if np.any(region.hi_m < grid.origin) or np.any(region.lo_m >= grid.upper_m):
        raise InputError("goal_region", f"{where} lies outside the world, which spans "
                                        f"{fmt_point(grid.origin)}..{fmt_point(grid.upper_m)} m")
    mask = region.voxel_mask(grid, lo, hi) if np.all(hi > lo) else np.zeros((0, 0, 0), dtype=bool)
    idx = np.argwhere(mask)
    if len(idx) == 0:
        raise InputError("goal_region", f"{where} contains no voxel centre of the world (resolution "
                                        f"{fmt_point(grid.resolution)} m); make it larger")
    free = np.asarray(world.is_free(grid.voxel_to_world(idx + lo)), dtype=bool)
    if not free.any():
        raise InputError("goal_region", f"{where} lies entirely inside obstacles: all {len(idx)} of its voxels are "
                                        f"blocked in the inflated map (obstacles grown by {world.inflation_m:.2f} m)")
    mask[tuple((idx[~free]).T)] = False
    return GoalVoxels(lo, mask)


def representative_point(world: Any, region: GoalRegion, start_m) -> np.ndarray:
    """The free goal voxel centre nearest ``start_m`` (metres): the point-goal stand-in of a region.

    Planners without goal sets (RRT, ACO, OMPL, hybrid-ft-astar) plan to it, FT-A*'s traction
    potential and eq. 19's direction of travel use it, and ``PlanningProblem.goal_m`` holds it.
    """
    gv = goal_voxels(world, region)
    P = world.grid.voxel_to_world(gv.voxels())
    s = np.asarray(start_m, dtype=np.float64).reshape(3)
    return P[int(np.argmin(((P - s) ** 2).sum(1)))].copy()
