"""A self-contained interactive HTML report: the world in 3D, every planner's path, the metrics.

:func:`write_report` writes **one** HTML file with plotly.js embedded inline (no
CDN, no network needed to open it).  Per scenario it holds

* a 3D scene: obstacles as meshes (spheres and ellipsoids as latitude-longitude
  meshes, boxes as 12 triangles, vertical cylinders with caps), a voxel map as the
  mesh of its exposed voxel faces (pooled to a coarse grid), a seabed terrain as
  a surface coloured by depth, start and goal markers, one toggleable trace per
  planner's path (hover: position, arc length, heading, pitch, clearance), the
  planners' waypoints and the flown trajectories (if given), and the unit
  safety field as an isosurface layer that is hidden until switched on in the
  legend;
* 2D panels along the path, per planner: heading, pitch and clearance against
  arc length (flown runs dashed, against their guidance progress);
* a metrics table with the paper's Table 4 columns (distance, number of nodes,
  search time) and the other path metrics, plus a tracking table for flown runs.

Everything is decimated so that large worlds stay light (see the ``MAX_*``
constants): a ``paper-10`` report with four planners is about 6.5 MB, of which
plotly.js is 4.8 MB.  Strings from scenario files or the command line are HTML
escaped; plotly's own JSON encoder escapes ``<``, ``>`` and ``/`` so no
``</script>`` can appear inside the embedded figure data (checked again here).
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..world.grid import VoxelGrid

#: Most points drawn per path, flown trajectory or 2D line (corners are kept first).
MAX_PATH_POINTS = 3000
#: Latitude-longitude segments of sphere/ellipsoid meshes (vertices = (U + 1) * (V + 1)).
SPHERE_SEGMENTS = (36, 18)
#: Segments around a cylinder.
CYLINDER_SEGMENTS = 48
#: Voxel maps are pooled (any blocked) to at most this many cells per axis...
VOXEL_MESH_MAX_CELLS = 96
#: ...and coarser still until the exposed-face mesh has at most this many quads.
VOXEL_MESH_MAX_FACES = 40_000
#: The safety-field layer samples the reference field on at most this many points per axis.
FIELD_MAX_CELLS = 40
#: Field values drawn as isosurfaces (the unit field: about 1 at obstacle surfaces).
FIELD_LEVELS = (0.25, 1.0)
#: Terrain surfaces are decimated to at most this many cells per axis.
TERRAIN_MAX_CELLS = 150

OBSTACLE_COLOUR = "#7f9fb0"
_FALLBACK_COLOURS = ("#2ca02c", "#17becf", "#9edae5", "#aec7e8", "#ffbb78", "#98df8a", "#c5b0d5", "#c49c94")
_PLOTLY_CONFIG = {"displaylogo": False, "responsive": True, "scrollZoom": True,
                  "toImageButtonOptions": {"format": "png", "scale": 2}}


def _esc(s: Any) -> str:
    """Escape text for HTML (element content and attribute values)."""
    return html.escape(str(s), quote=True)


def _pesc(s: Any) -> str:
    """Escape text shown by plotly (trace names, titles, hover templates).

    Plotly renders a few HTML-like tags in its text and decodes ``&lt;``/``&gt;``/``&amp;``,
    so escaping those three shows the literal text and lets no markup through.
    """
    return html.escape(str(s), quote=False)


def _colour(name: str, i: int) -> str:
    from .scene import PLANNER_COLOURS

    return PLANNER_COLOURS.get(name, _FALLBACK_COLOURS[i % len(_FALLBACK_COLOURS)])


# ============================================================================ geometry
def _ellipsoid_mesh(centre, radii, segments=SPHERE_SEGMENTS):
    nu, nv = segments
    u = np.linspace(0.0, 2 * np.pi, nu + 1)
    v = np.linspace(0.0, np.pi, nv + 1)
    U, V = np.meshgrid(u, v, indexing="ij")
    c, r = np.asarray(centre, float), np.asarray(radii, float)
    P = np.stack([c[0] + r[0] * np.cos(U) * np.sin(V), c[1] + r[1] * np.sin(U) * np.sin(V),
                  c[2] + r[2] * np.cos(V)], axis=-1).reshape(-1, 3)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b, cc, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    T = np.concatenate([np.stack([a, b, cc], -1).reshape(-1, 3), np.stack([a, cc, d], -1).reshape(-1, 3)])
    return P, T


def _box_mesh(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    P = np.array([[(hi if (n >> k) & 1 else lo)[k] for k in range(3)] for n in range(8)])
    # vertex n has x from bit 0, y from bit 1, z from bit 2
    T = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6],   # z = lo, z = hi
                  [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],   # y = lo, y = hi
                  [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])  # x = lo, x = hi
    return P, T


def _cylinder_mesh(centre_xy, radius, z_min, z_max, n=CYLINDER_SEGMENTS):
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    x = centre_xy[0] + radius * np.cos(t)
    y = centre_xy[1] + radius * np.sin(t)
    bottom = np.column_stack([x, y, np.full(n, z_min)])
    top = np.column_stack([x, y, np.full(n, z_max)])
    P = np.vstack([bottom, top, [[centre_xy[0], centre_xy[1], z_min], [centre_xy[0], centre_xy[1], z_max]]])
    i = np.arange(n)
    j = (i + 1) % n
    cb, ct = 2 * n, 2 * n + 1
    T = np.concatenate([np.column_stack([i, j, n + i]), np.column_stack([j, n + j, n + i]),
                        np.column_stack([np.full(n, cb), j, i]), np.column_stack([np.full(n, ct), n + i, n + j])])
    return P, T


def obstacle_mesh(ob) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of an analytic obstacle primitive."""
    if ob.kind == "sphere":
        return _ellipsoid_mesh(ob.center, (ob.radius,) * 3)
    if ob.kind == "ellipsoid":
        return _ellipsoid_mesh(ob.center, ob.radii)
    if ob.kind == "box":
        return _box_mesh(ob.min, ob.max)
    if ob.kind == "cylinder":
        return _cylinder_mesh(ob.center, ob.radius, ob.z_min, ob.z_max)
    lo, hi = ob.aabb()  # unknown primitive: its bounding box
    return _box_mesh(lo, hi)


def _describe(ob) -> str:
    f = lambda v: "(" + ", ".join(f"{x:g}" for x in v) + ")"  # noqa: E731
    if ob.kind == "sphere":
        return f"sphere centre {f(ob.center)} m, radius {ob.radius:g} m"
    if ob.kind == "ellipsoid":
        return f"ellipsoid centre {f(ob.center)} m, radii {f(ob.radii)} m"
    if ob.kind == "box":
        return f"box {f(ob.min)} .. {f(ob.max)} m"
    if ob.kind == "cylinder":
        return f"cylinder axis {f(ob.center)} m, radius {ob.radius:g} m, z {ob.z_min:g} .. {ob.z_max:g} m"
    return str(ob.kind)


def _pool_any(a: np.ndarray, f: int) -> np.ndarray:
    """Boolean block-``any`` pooling by ``f`` on every axis (zero-padded to a multiple)."""
    if f == 1:
        return a.astype(bool)
    pad = [(0, (-n) % f) for n in a.shape]
    b = np.pad(a.astype(bool), pad)
    nx, ny, nz = (n // f for n in b.shape)
    return b.reshape(nx, f, ny, f, nz, f).any(axis=(1, 3, 5))


def voxel_surface_mesh(blocked: np.ndarray, grid: VoxelGrid, max_cells: int = VOXEL_MESH_MAX_CELLS,
                       max_faces: int = VOXEL_MESH_MAX_FACES) -> tuple[np.ndarray, np.ndarray, int]:
    """Mesh of the exposed faces of a blocked-voxel array (X, Y, Z), pooled to keep it small.

    Voxels are pooled by ``f`` per axis (a coarse cell is blocked if any voxel in it is),
    ``f`` growing until the grid has at most ``max_cells`` cells per axis and at most
    ``max_faces`` exposed faces.  Returns vertices (metres), triangles and ``f``.
    """
    blocked = np.asarray(blocked, bool)
    f = max(1, math.ceil(max(blocked.shape) / max_cells))
    while True:
        C = _pool_any(blocked, f)
        faces = []  # per axis: lattice index (plane along axis, cell on the other two) of each exposed face
        for axis in range(3):
            pad = [(0, 0)] * 3
            pad[axis] = (1, 1)
            P = np.pad(C, pad)
            lo = [slice(None)] * 3
            hi = [slice(None)] * 3
            lo[axis], hi[axis] = slice(0, -1), slice(1, None)
            A, B = P[tuple(lo)], P[tuple(hi)]  # consecutive cells along axis; face between them
            plane = np.argwhere(A != B)  # index along axis = plane position (0..n)
            faces.append((axis, plane))
        n_faces = sum(len(p) for _, p in faces)
        if n_faces <= max_faces or f >= max(blocked.shape):
            break
        f = max(f + 1, int(math.ceil(f * math.sqrt(n_faces / max_faces))))
    shape = np.asarray(C.shape)
    corners = []
    for axis, plane in faces:
        a, b = [k for k in range(3) if k != axis]
        for da, db in ((0, 0), (1, 0), (1, 1), (0, 1)):
            q = plane.copy()
            q[:, a] += da
            q[:, b] += db
            corners.append(q)
    if not n_faces:
        return np.empty((0, 3)), np.empty((0, 3), dtype=np.int64), f
    # corners[4 * axis + c]: corner c of every face normal to axis; stack them into quads
    quads = []
    for axis in range(3):
        quads.append(np.stack(corners[4 * axis:4 * axis + 4], axis=1))  # (n, 4, 3)
    Q = np.concatenate(quads)  # (F, 4, 3) lattice points
    key = (Q[..., 0] * (shape[1] + 1) + Q[..., 1]) * (shape[2] + 1) + Q[..., 2]
    uniq, inv = np.unique(key.ravel(), return_inverse=True)
    inv = inv.reshape(-1, 4)
    L = np.stack([uniq // ((shape[1] + 1) * (shape[2] + 1)), (uniq // (shape[2] + 1)) % (shape[1] + 1),
                  uniq % (shape[2] + 1)], axis=-1)
    V = np.minimum(grid.origin + L * f * grid.resolution, grid.upper_m)
    T = np.concatenate([inv[:, [0, 1, 2]], inv[:, [0, 2, 3]]])
    return V, T, f


def _decimate(n: int, max_points: int, keep: np.ndarray | None = None) -> np.ndarray:
    """Indices of at most ``max_points`` of ``n`` samples: the ends, ``keep`` (if it fits), then uniform."""
    if n <= max_points:
        return np.arange(n)
    must = np.array([0, n - 1])
    if keep is not None and len(keep):
        k = np.asarray(keep, dtype=np.int64)
        if len(k) > max_points // 2:
            k = k[np.round(np.linspace(0, len(k) - 1, max_points // 2)).astype(np.int64)]
        must = np.union1d(must, k)
    fill = np.round(np.linspace(0, n - 1, max(max_points - len(must), 2))).astype(np.int64)
    idx = np.union1d(must, fill)
    if len(idx) > max_points:  # overlaps are rare; drop surplus filler points evenly
        extra = np.setdiff1d(idx, must)
        drop = extra[np.round(np.linspace(0, len(extra) - 1, len(idx) - max_points)).astype(np.int64)]
        idx = np.setdiff1d(idx, drop)
    return idx


def _corner_samples(S: np.ndarray, min_turn_deg: float = 5.0) -> np.ndarray:
    """Indices of samples where the path turns by more than ``min_turn_deg``."""
    if len(S) < 3:
        return np.zeros(0, dtype=np.int64)
    d = np.diff(S, axis=0)
    n = np.linalg.norm(d, axis=1)
    n[n == 0] = 1.0
    u = d / n[:, None]
    c = np.clip((u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)
    return np.flatnonzero(c < math.cos(math.radians(min_turn_deg))) + 1


def _arc_length(S: np.ndarray) -> np.ndarray:
    if len(S) < 2:
        return np.zeros(len(S))
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(S, axis=0), axis=1))])


def _finite(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    return np.where(np.isfinite(a), a, np.nan)


# ============================================================================ per-path data
class _PathData:
    """What the report shows of one planner's path (full resolution; decimated when drawn)."""

    def __init__(self, setup, result):
        from ..path.polyline import headings_and_pitch

        S = np.asarray(result.samples, dtype=np.float64).reshape(-1, 3)
        self.samples = S
        self.s = _arc_length(S)
        if result.headings_rad is not None and len(result.headings_rad) == len(S):
            psi, theta = np.asarray(result.headings_rad), np.asarray(result.pitch_rad)
        else:
            psi, theta = headings_and_pitch(S)
        self.heading_deg = np.degrees(np.unwrap(psi)) if len(psi) else psi
        self.heading_wrapped_deg = np.degrees(np.mod(psi, 2 * np.pi))
        self.pitch_deg = np.degrees(theta)
        self.clearance = _finite(setup.world.clearance(S)) if len(S) else np.zeros(0)
        self.keep = _decimate(len(S), MAX_PATH_POINTS, _corner_samples(S))


# ============================================================================ 3D figure
def _mesh_trace(V, T, name, colour, legendgroup, showlegend, hover, opacity=1.0, **kw):
    import plotly.graph_objects as go

    if "intensity" in kw:
        colour = None

    return go.Mesh3d(
        x=V[:, 0].astype(np.float32), y=V[:, 1].astype(np.float32), z=V[:, 2].astype(np.float32),
        i=T[:, 0].astype(np.int32), j=T[:, 1].astype(np.int32), k=T[:, 2].astype(np.int32),
        color=colour, opacity=opacity, name=name, legendgroup=legendgroup,
        showlegend=showlegend, hovertemplate=hover + "<extra></extra>",
        lighting=dict(ambient=0.55, diffuse=0.7, specular=0.15, roughness=0.8), **kw)


def _scene_traces(setup, runs, flown, paths, field) -> list:
    import plotly.graph_objects as go

    world = setup.world
    traces = []
    obstacles = list(world.obstacles)
    for n, ob in enumerate(obstacles):
        V, T = obstacle_mesh(ob)
        tr = _mesh_trace(V, T, f"obstacles ({len(obstacles)})", OBSTACLE_COLOUR, "obstacles", n == 0,
                         _pesc(f"obstacle {n + 1}: {_describe(ob)}"))
        tr.meta = {"role": "obstacle", "kind": ob.kind}
        traces.append(tr)
    if world.voxel_map is not None:
        V, T, f = voxel_surface_mesh(world.voxel_map.blocked, world.grid)
        if len(T):
            tr = _mesh_trace(V, T, "voxel map" + (f" (pooled {f}×)" if f > 1 else ""), OBSTACLE_COLOUR, "voxelmap",
                             True, "blocked voxels<br>z %{z:.1f} m", opacity=0.45, intensity=V[:, 2].astype(np.float32),
                             colorscale=[[0, "#6f8fa3"], [1, "#e3ecf1"]], showscale=False, flatshading=True)
            tr.meta = {"role": "voxel_map", "pool": int(f)}
            traces.append(tr)
    if world.terrain is not None:
        traces.append(_terrain_trace(world))
    if field:
        tr = _field_trace(setup)
        if tr is not None:
            traces.append(tr)
    start, goal = setup.problem.start_m, setup.problem.goal_m
    for label, p, colour, symbol in (("start", start, "#2ca02c", "circle"), ("goal", goal, "#d62728", "diamond")):
        traces.append(go.Scatter3d(
            x=[p[0]], y=[p[1]], z=[p[2]], mode="markers+text", text=[label], textposition="top center",
            marker=dict(size=7, color=colour, symbol=symbol, line=dict(color="black", width=1)), name=label,
            hovertemplate=f"{label}<br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m<extra></extra>",
            meta={"role": label}))
    first_wp = True
    for i, (name, (result, _)) in enumerate(runs.items()):
        pd = paths.get(name)
        if pd is None:
            continue
        k = pd.keep
        S = pd.samples[k]
        custom = np.column_stack([pd.s[k], pd.heading_wrapped_deg[k], pd.pitch_deg[k], pd.clearance[k]]).astype(np.float32)
        nm = _pesc(name)
        traces.append(go.Scatter3d(
            x=S[:, 0].astype(np.float32), y=S[:, 1].astype(np.float32), z=S[:, 2].astype(np.float32), mode="lines",
            line=dict(color=_colour(name, i), width=6), name=nm, legendgroup=f"path-{i}", customdata=custom,
            hovertemplate=(f"<b>{nm}</b><br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m"
                           "<br>arc length %{customdata[0]:.1f} m<br>heading %{customdata[1]:.1f}°"
                           "<br>pitch %{customdata[2]:.1f}°<br>clearance %{customdata[3]:.2f} m<extra></extra>"),
            meta={"role": "path", "planner": str(name)}))
        W = np.asarray(result.waypoints, dtype=np.float64).reshape(-1, 3)
        if len(W):
            W = W[_decimate(len(W), MAX_PATH_POINTS)]
            traces.append(go.Scatter3d(
                x=W[:, 0].astype(np.float32), y=W[:, 1].astype(np.float32), z=W[:, 2].astype(np.float32),
                mode="markers", marker=dict(size=2.5, color=_colour(name, i)), name="waypoints",
                legendgroup="waypoints", showlegend=first_wp, visible="legendonly",
                hovertemplate=f"{nm} waypoint<br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m<extra></extra>",
                meta={"role": "waypoints", "planner": str(name)}))
            first_wp = False
    for i, (name, tr) in enumerate((flown or {}).items()):
        if tr is None or len(getattr(tr, "t", [])) == 0:
            continue
        colour = _colour(name, list(runs).index(name) if name in runs else i)
        P = np.asarray(tr.eta)[:, :3]
        k = _decimate(len(P), MAX_PATH_POINTS)
        custom = np.column_stack([np.asarray(tr.t)[k], np.degrees(np.mod(np.asarray(tr.eta)[k, 3], 2 * np.pi)),
                                  _finite(tr.cross_track_error_m)[k]]).astype(np.float32)
        nm = _pesc(f"{name} flown")
        traces.append(go.Scatter3d(
            x=P[k, 0].astype(np.float32), y=P[k, 1].astype(np.float32), z=P[k, 2].astype(np.float32), mode="lines",
            line=dict(color=colour, width=3, dash="dash"), name=nm, legendgroup=f"flown-{i}", customdata=custom,
            hovertemplate=(f"<b>{nm}</b><br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m<br>t %{{customdata[0]:.1f}} s"
                           "<br>heading %{customdata[1]:.1f}°<br>cross-track %{customdata[2]:.2f} m<extra></extra>"),
            meta={"role": "flown", "planner": str(name)}))
    return traces


def _terrain_trace(world):
    import plotly.graph_objects as go

    t = world.terrain
    b = t.bathy
    si = max(1, math.ceil((len(b.x_m) - 1) / TERRAIN_MAX_CELLS))
    sj = max(1, math.ceil((len(b.y_m) - 1) / TERRAIN_MAX_CELLS))
    ii = np.unique(np.r_[np.arange(0, len(b.x_m), si), len(b.x_m) - 1])
    jj = np.unique(np.r_[np.arange(0, len(b.y_m), sj), len(b.y_m) - 1])
    Z = np.minimum(np.asarray(b.elevation_m)[np.ix_(ii, jj)], 0.0)
    Z = np.maximum(Z, world.grid.origin[2])
    depth = -Z
    land = np.asarray(b.land_mask)[np.ix_(ii, jj)]
    colour = np.where(land, np.nan, depth)
    return go.Surface(
        x=np.asarray(b.x_m)[ii].astype(np.float32), y=np.asarray(b.y_m)[jj].astype(np.float32),
        z=Z.T.astype(np.float32), surfacecolor=colour.T.astype(np.float32), colorscale="Viridis", reversescale=True,
        cmin=0.0, cmax=max(float(np.nanmax(depth)), 1e-9), opacity=0.9, name="seabed", showlegend=True,
        colorbar=dict(title=dict(text="depth (m)"), len=0.5, x=1.0, thickness=14),
        hovertemplate="seabed<br>x %{x:.0f} m, y %{y:.0f} m<br>elevation %{z:.1f} m<extra></extra>",
        meta={"role": "terrain"})


def field_samples(setup, max_cells: int = FIELD_MAX_CELLS):
    """The reference safety field sampled on a coarse grid: axes (metres) and values (nx, ny, nz)."""
    from ..pipeline import reference_field

    grid = setup.world.grid
    F = VoxelGrid.interior(reference_field(setup))
    axes, idx = [], []
    for a in range(3):
        n = grid.shape[a]
        step = max(1, math.ceil(n / max_cells))
        ix = np.arange(min(step // 2, n - 1), n, step)
        idx.append(ix)
        axes.append(grid.axis_centres(a)[ix])
    return axes, np.asarray(F[np.ix_(*idx)], dtype=np.float32)


def _field_trace(setup, levels=FIELD_LEVELS):
    import plotly.graph_objects as go

    try:
        (xs, ys, zs), F = field_samples(setup)
    except MemoryError:  # pragma: no cover - a field the world cannot afford: leave the layer out
        return None
    if not np.any(min(levels) <= F):
        return None
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    return go.Isosurface(
        x=X.ravel().astype(np.float32), y=Y.ravel().astype(np.float32), z=Z.ravel().astype(np.float32),
        value=F.ravel(), isomin=float(min(levels)), isomax=float(max(levels)), surface=dict(count=len(levels)),
        caps=dict(x_show=False, y_show=False, z_show=False), colorscale=[[0, "#fdd49e"], [1, "#d7301f"]],
        showscale=False, opacity=0.3, name="safety field (E = " + ", ".join(f"{v:g}" for v in levels) + ")",
        showlegend=True, visible="legendonly",
        hovertemplate="safety field<br>E %{value:.2f}<extra></extra>",
        meta={"role": "field", "levels": list(levels), "shape": list(F.shape)})


def _scene_layout(setup, height: int):
    grid = setup.world.grid
    lo, hi = grid.origin, grid.upper_m
    size = np.maximum(hi - lo, 1e-9)
    ratio = np.maximum(size / size.max(), 0.3)
    terrain = setup.world.terrain is not None
    titles = ("x east (m)", "y north (m)", "z elevation (m)") if terrain else ("x (m)", "y (m)", "z (m)")
    axis = lambda a: dict(title=dict(text=titles[a]), range=[float(lo[a]), float(hi[a])],  # noqa: E731
                          backgroundcolor="#f4f6f8", gridcolor="#d0d7de", showbackground=True)
    return dict(
        height=height, margin=dict(l=0, r=0, t=30, b=0), paper_bgcolor="white",
        title=dict(text="3D scene: drag to rotate, scroll to zoom, click legend entries to toggle", x=0.01,
                   font=dict(size=13)),
        scene=dict(xaxis=axis(0), yaxis=axis(1), zaxis=axis(2), aspectmode="manual",
                   aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
                   camera=dict(eye=dict(x=1.35, y=-1.45, z=0.72), center=dict(x=0, y=0, z=-0.12),
                               up=dict(x=0, y=0, z=1))),
        legend=dict(x=0.0, y=0.98, bgcolor="rgba(255,255,255,0.85)", bordercolor="#ccc", borderwidth=1,
                    font=dict(size=12), groupclick="togglegroup"),
        hoverlabel=dict(namelength=-1),
    )


def scene_figure(setup, runs: dict, flown: dict | None = None, field: bool = True, height: int = 720, paths=None):
    """The plotly 3D figure of one scenario (see the module docs)."""
    import plotly.graph_objects as go

    paths = paths if paths is not None else _paths(setup, runs)
    fig = go.Figure(_scene_traces(setup, runs, flown, paths, field))
    fig.update_layout(**_scene_layout(setup, height))
    return fig


# ============================================================================ 2D panels
def profile_figure(setup, runs: dict, flown: dict | None = None, height: int = 640, paths=None):
    """Heading, pitch and clearance against arc length, one line per planner (flown runs dashed)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    paths = paths if paths is not None else _paths(setup, runs)
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                        subplot_titles=("heading angle along the path", "pitch angle along the path",
                                        "clearance to the nearest obstacle surface"))
    for i, name in enumerate(runs):
        pd = paths.get(name)
        if pd is None:
            continue
        k = pd.keep
        nm = _pesc(name)
        colour = _colour(name, i)
        for row, y, unit in ((1, pd.heading_deg, "°"), (2, pd.pitch_deg, "°"), (3, pd.clearance, " m")):
            fig.add_trace(go.Scatter(
                x=pd.s[k].astype(np.float32), y=np.asarray(y)[k].astype(np.float32), mode="lines",
                line=dict(color=colour, width=2), name=nm, legendgroup=f"path-{i}", showlegend=row == 1,
                hovertemplate=f"{nm}<br>s %{{x:.1f}} m<br>%{{y:.2f}}{unit}<extra></extra>",
                meta={"role": "profile", "planner": str(name), "row": row}), row=row, col=1)
    for i, (name, tr) in enumerate((flown or {}).items()):
        if tr is None or len(getattr(tr, "t", [])) == 0:
            continue
        colour = _colour(name, list(runs).index(name) if name in runs else i)
        P = np.asarray(tr.eta)[:, :3]
        k = _decimate(len(P), MAX_PATH_POINTS)
        s = np.asarray(tr.progress_m)[k]
        clear = _finite(setup.world.clearance(P[k]))
        nm = _pesc(f"{name} flown")
        for row, y, unit in ((1, np.degrees(np.unwrap(np.asarray(tr.eta)[:, 3]))[k], "°"), (3, clear, " m")):
            fig.add_trace(go.Scatter(
                x=s.astype(np.float32), y=np.asarray(y).astype(np.float32), mode="lines",
                line=dict(color=colour, width=1.5, dash="dash"), name=nm, legendgroup=f"flown-{i}",
                showlegend=row == 1,
                hovertemplate=f"{nm}<br>progress %{{x:.1f}} m<br>%{{y:.2f}}{unit}<extra></extra>",
                meta={"role": "profile-flown", "planner": str(name), "row": row}), row=row, col=1)
    need = float(setup.limits.radius_m) + float(setup.scenario.vehicle.safety_margin_m)
    if need > 0:
        fig.add_hline(y=need, line=dict(color="#555", dash="dot", width=1), row=3, col=1,
                      annotation_text=f"vehicle radius + margin = {need:.2f} m", annotation_position="top left",
                      annotation_font_size=10)
    fig.update_yaxes(title_text="heading (deg)", row=1, col=1)
    fig.update_yaxes(title_text="pitch (deg)", row=2, col=1)
    fig.update_yaxes(title_text="clearance (m)", rangemode="tozero", row=3, col=1)
    fig.update_xaxes(title_text="arc length along the path (m)", row=3, col=1)
    fig.update_layout(height=height, margin=dict(l=60, r=20, t=40, b=50), hovermode="closest",
                      legend=dict(orientation="h", y=1.06, x=0.0), plot_bgcolor="#fafbfc")
    return fig


# ============================================================================ tables
def _fmt(v, nd=2, unit=""):
    if v is None:
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    v = float(v)
    if math.isinf(v):
        return "∞"
    if math.isnan(v):
        return "–"
    return f"{v:,.{nd}f}{unit}"


_METRIC_COLUMNS = (
    # (header, title attribute, getter(result, metrics), digits)
    ("distance (m)", "path length", lambda r, m: m.get("length_m"), 1),
    ("nodes", "expanded nodes (grid search) / tree size / visited voxels", lambda r, m: int(r.expanded_nodes), 0),
    ("search time (s)", "search alone", lambda r, m: r.search_time_s, 3),
    ("total time (s)", "everything the planner did", lambda r, m: r.total_time_s, 3),
    ("min clearance (m)", "to the un-inflated obstacle surfaces", lambda r, m: m.get("min_clearance_m"), 2),
    ("mean clearance (m)", "mean over the path samples", lambda r, m: m.get("mean_clearance_m"), 2),
    ("risk integral", "∫ E ds of the unit reference safety field", lambda r, m: m.get("risk_integral"), 1),
    ("waypoints", "the planner's nodes", lambda r, m: m.get("n_waypoints"), 0),
    ("turning points", "vertices where the direction changes", lambda r, m: m.get("turning_points"), 0),
    ("max turn (deg)", "largest turning angle at a waypoint", lambda r, m: m.get("max_turn_angle_deg"), 1),
    ("max curvature (1/m)", "∞ for polylines with corners", lambda r, m: _curv(r, m), 3),
    ("max pitch (deg)", "steepest climb or dive", lambda r, m: m.get("max_pitch_deg"), 1),
)


def _curv(r, m):
    k = m.get("max_curvature")
    if k is None and r.found:
        return math.inf  # unbounded: a polyline with corners
    return k


def _metrics_for(setup, result, metrics):
    if metrics is None or "length_m" not in metrics:
        from ..metrics import path_metrics
        from ..pipeline import reference_safety

        metrics = {**(metrics or {}), **path_metrics(setup.world, result, safety_fn=reference_safety(setup))}
    return metrics


def metrics_table_html(setup, runs: dict) -> str:
    """The metrics table (HTML), one row per planner; every string escaped."""
    head = "".join(f'<th title="{_esc(t)}">{_esc(h)}</th>' for h, t, _, _ in _METRIC_COLUMNS)
    rows = []
    for i, (name, (result, metrics)) in enumerate(runs.items()):
        m = _metrics_for(setup, result, metrics)
        status = "found" if result.found else (result.status + (f": {result.message}" if result.message else ""))
        cells = "".join(f"<td>{_esc(_fmt(get(result, m), nd))}</td>" if result.found or h in ("nodes", "search time (s)", "total time (s)")
                        else "<td>–</td>" for h, _, get, nd in _METRIC_COLUMNS)
        rows.append(f'<tr><th scope="row"><span class="swatch" style="background:{_esc(_colour(name, i))}"></span>'
                    f'{_esc(name)}</th><td class="{"ok" if result.found else "fail"}">{_esc(status)}</td>{cells}</tr>')
    return ('<table class="metrics"><thead><tr><th>planner</th><th>success</th>' + head + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>")


def tracking_table_html(runs: dict, flown: dict) -> str:
    cols = (("reached goal", "reached_goal", 0), ("reason", "reason", 0), ("time to goal (s)", "time_to_goal_s", 1),
            ("max cross-track (m)", "max_cross_track_error_m", 2), ("rms cross-track (m)", "rms_cross_track_error_m", 2),
            ("min clearance flown (m)", "min_clearance_flown_m", 2), ("flown distance (m)", "flown_distance_m", 1),
            ("energy (J)", "energy_j", 0))
    rows = []
    names = list(runs)
    for i, (name, tr) in enumerate(flown.items()):
        if tr is None:
            continue
        cells = []
        for _, attr, nd in cols:
            v = getattr(tr, attr, None)
            cells.append(f"<td>{_esc(v if isinstance(v, str) else _fmt(v, nd))}</td>")
        colour = _colour(name, names.index(name) if name in names else i)
        rows.append(f'<tr><th scope="row"><span class="swatch" style="background:{_esc(colour)}"></span>'
                    f'{_esc(name)}</th>{"".join(cells)}</tr>')
    if not rows:
        return ""
    head = "".join(f"<th>{_esc(h)}</th>" for h, _, _ in cols)
    return ('<h3>Closed-loop tracking (LOS guidance + PID on the vehicle model)</h3><table class="metrics">'
            f"<thead><tr><th>planner</th>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")


def _facts_html(setup) -> str:
    g = setup.world.grid
    w = setup.world
    sz = g.size_m
    items = [
        ("world", f"{sz[0]:g} × {sz[1]:g} × {sz[2]:g} m, voxels {g.shape[0]}×{g.shape[1]}×{g.shape[2]} "
                  f"at {'×'.join(f'{r:g}' for r in g.resolution)} m"),
        ("obstacles", f"{len(w.obstacles)} primitives" + (", voxel map" if w.voxel_map is not None else "")
         + (", seabed terrain" if w.terrain is not None else "")),
        ("start → goal", "(" + ", ".join(f"{v:g}" for v in setup.problem.start_m) + ") → ("
         + ", ".join(f"{v:g}" for v in setup.problem.goal_m) + ") m"),
        ("vehicle", f"{setup.scenario.vehicle.model}: radius {setup.limits.radius_m:.2f} m, safety margin "
                    f"{setup.scenario.vehicle.safety_margin_m:g} m, obstacles inflated by {w.inflation_m:.2f} m, "
                    f"turning radius {setup.limits.turning_radius_m:.1f} m, pitch limit "
                    f"{math.degrees(setup.limits.max_pitch_rad):.1f}°"),
    ]
    return '<dl class="facts">' + "".join(f"<dt>{_esc(k)}</dt><dd>{_esc(v)}</dd>" for k, v in items) + "</dl>"


# ============================================================================ the page
_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#1b1f23;background:#fff}
header{padding:14px 24px;background:#0b3d5c;color:#fff}header h1{margin:0;font-size:22px}
header p{margin:4px 0 0;opacity:.85;font-size:14px}
main{padding:8px 24px 40px}section.scenario{margin-top:18px;border-top:2px solid #0b3d5c;padding-top:6px}
section.scenario h2{margin:6px 0}p.desc{margin:2px 0 8px;color:#444;max-width:70em}
dl.facts{display:grid;grid-template-columns:max-content auto;gap:2px 14px;font-size:13px;margin:6px 0 10px}
dl.facts dt{font-weight:600;color:#333}dl.facts dd{margin:0}
table.metrics{border-collapse:collapse;font-size:13px;margin:8px 0 14px}
table.metrics th,table.metrics td{border:1px solid #d0d7de;padding:3px 8px;text-align:right;white-space:nowrap}
table.metrics thead th{background:#eef2f5;text-align:center;white-space:normal;min-width:4.5em;max-width:8em}table.metrics tbody th{text-align:left}
td.ok{color:#1a7f37;text-align:center!important}td.fail{color:#cf222e;text-align:left!important;white-space:normal!important}
span.swatch{display:inline-block;width:12px;height:12px;border-radius:2px;margin-right:6px;vertical-align:-1px}
.plot3d{width:100%;min-height:560px}.help{font-size:12px;color:#555;margin:4px 0}
nav ul{margin:6px 0;padding-left:20px}.scroll{overflow-x:auto}
"""

_HELP = ("Legend: click an entry to show or hide that layer, double-click to show it alone. "
         "The safety field isosurfaces and the waypoints start hidden. Hover a path for position, arc length, "
         "heading (from +x, counter-clockwise), pitch and clearance at that sample.")


def _paths(setup, runs: dict) -> dict:
    return {name: _PathData(setup, result) for name, (result, _) in runs.items()
            if result.found and len(result.samples) > 1}


def _figure_div(fig, div_id: str) -> str:
    import plotly.io as pio

    out = pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=div_id, config=_PLOTLY_CONFIG,
                      default_width="100%", default_height=f"{fig.layout.height or 600}px")
    # plotly's JSON encoder escapes '<', '>' and '/' inside strings; keep the guarantee explicit
    body = out.split("<script", 1)[1] if "<script" in out else ""
    inner = body.split(">", 1)[1].rsplit("</script>", 1)[0] if body else ""
    if "</script" in inner.lower() or "<!--" in inner:
        raise RuntimeError("figure data would break out of its <script> element")  # pragma: no cover
    return out


def _section_html(k: int, setup, runs: dict, flown: dict | None, field: bool) -> str:
    paths = _paths(setup, runs)
    sc = setup.scenario
    parts = [f'<section class="scenario" id="scenario-{k}"><h2>{_esc(sc.name)}</h2>']
    if sc.description:
        parts.append(f'<p class="desc">{_esc(sc.description)}</p>')
    parts.append(_facts_html(setup))
    parts.append(f'<p class="help">{_esc(_HELP)}</p>')
    parts.append(_figure_div(scene_figure(setup, runs, flown, field, paths=paths), f"ftastar-scene-{k}"))
    parts.append("<h3>Metrics (paper Table 4 columns first)</h3>")
    parts.append('<div class="scroll">' + metrics_table_html(setup, runs) + "</div>")
    if flown:
        parts.append('<div class="scroll">' + tracking_table_html(runs, flown) + "</div>")
    if paths or flown:
        parts.append("<h3>Along the path</h3>")
        parts.append(_figure_div(profile_figure(setup, runs, flown, paths=paths), f"ftastar-profile-{k}"))
    parts.append("</section>")
    return "\n".join(parts)


def _plotly_js() -> str:
    from plotly.offline import get_plotlyjs

    js = get_plotlyjs()
    if "</script" in js.lower():  # pragma: no cover - plotly's bundle never contains it
        js = js.replace("</script", "<\\/script").replace("</SCRIPT", "<\\/SCRIPT")
    return js


def _normalise(setup_or_sections, runs, flown) -> list[tuple]:
    if isinstance(setup_or_sections, (list, tuple)) and runs is None:
        out = []
        for item in setup_or_sections:
            item = tuple(item)
            if len(item) == 2:
                item = (*item, None)
            if len(item) != 3:
                raise ValueError("each section is (setup, runs) or (setup, runs, flown)")
            out.append(item)
        return out
    if runs is None:
        raise ValueError("write_report(path, setup, runs, flown=None) or write_report(path, [(setup, runs, flown), ...])")
    return [(setup_or_sections, runs, flown)]


def report_html(setup_or_sections, runs: dict | None = None, flown: dict | None = None, *, title: str | None = None,
                field: bool = True) -> str:
    """The report as one HTML string (see :func:`write_report`)."""
    sections = _normalise(setup_or_sections, runs, flown)
    names = [s.scenario.name for s, _, _ in sections]
    if title is None:
        planners = []
        for _, r, _ in sections:
            planners += [n for n in r if n not in planners]
        title = (f"FT-A* report: {names[0]}" if len(names) == 1 else f"FT-A* report: {len(names)} scenarios")
        subtitle = "planners: " + ", ".join(planners)
    else:
        subtitle = ", ".join(names)
    body = [_section_html(k, s, r, f, field) for k, (s, r, f) in enumerate(sections)]
    nav = ""
    if len(sections) > 1:
        nav = "<nav><ul>" + "".join(f'<li><a href="#scenario-{k}">{_esc(n)}</a></li>' for k, n in enumerate(names)) \
              + "</ul></nav>"
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{_esc(title)}</title>\n<style>{_CSS}</style>\n"
        '<script type="text/javascript">window.PlotlyConfig = {MathJaxConfig: "local"};</script>\n'
        f'<script type="text/javascript">{_plotly_js()}</script>\n'
        f"</head>\n<body>\n<header><h1>{_esc(title)}</h1><p>{_esc(subtitle)}</p></header>\n<main>\n{nav}\n"
        + "\n".join(body) + "\n</main>\n</body>\n</html>\n"
    )


def write_report(path, setup_or_sections, runs: dict | None = None, flown: dict | None = None, *,
                 title: str | None = None, field: bool = True) -> Path:
    """Write a self-contained interactive HTML report and return its path.

    Call either as ``write_report(path, setup, {planner: (PlanResult, metrics)}, flown={planner: TrackResult})``
    for one scenario, or ``write_report(path, [(setup, runs, flown), ...])`` for one section per
    scenario (``flown`` may be omitted or None).  ``metrics`` is the dict of
    :func:`ftastar.pipeline.run` (or ``result_json``); None computes it.  ``field=False``
    leaves out the safety-field layer.
    """
    text = report_html(setup_or_sections, runs, flown, title=title, field=field)
    out = Path(path)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out


__all__ = [
    "FIELD_MAX_CELLS",
    "MAX_PATH_POINTS",
    "field_samples",
    "metrics_table_html",
    "obstacle_mesh",
    "profile_figure",
    "report_html",
    "scene_figure",
    "voxel_surface_mesh",
    "write_report",
]

