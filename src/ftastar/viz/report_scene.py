"""The report's 3D scene: obstacle, voxel-map, seabed, safety-field and current layers, endpoints, paths, flown runs."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..world.grid import VoxelGrid
from .report_common import (
    FIELD_LEVELS,
    FIELD_MAX_CELLS,
    MAX_PATH_POINTS,
    OBSTACLE_COLOUR,
    TERRAIN_MAX_CELLS,
    VOXEL_MESH_MAX_CELLS,
    VOXEL_MESH_MAX_FACES,
    colour_of,
    decimate,
    finite_or_nan,
    flown_series,
    paths_of,
    pesc,
)


def obstacle_mesh(ob) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of an analytic obstacle primitive (its own :meth:`mesh`)."""
    return ob.mesh()


def _pool_any(a: np.ndarray, f: int) -> np.ndarray:
    """Boolean block-``any`` pooling by ``f`` on every axis (zero-padded to a multiple)."""
    if f == 1:
        return a.astype(bool)
    pad = [(0, (-n) % f) for n in a.shape]
    b = np.pad(a.astype(bool), pad)
    nx, ny, nz = (n // f for n in b.shape)
    return np.asarray(b.reshape(nx, f, ny, f, nz, f).any(axis=(1, 3, 5)))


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
                         pesc(f"obstacle {n + 1}: {ob.describe()}"))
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
    current = getattr(setup, "current", None)  # the scenario's CurrentField (None: still water)
    if current is not None:
        from .currents_plot import current_cone_trace, placement

        tr = current_cone_trace(current, world.grid.origin, world.grid.upper_m, 0.0, **placement(world))
        if tr is not None:
            traces.append(tr)
    start, goal = setup.problem.start_m, setup.problem.goal_m
    region = goal_region_trace(setup.problem)
    if region is not None:
        traces.append(region)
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
        nm = pesc(name)
        traces.append(go.Scatter3d(
            x=S[:, 0].astype(np.float32), y=S[:, 1].astype(np.float32), z=S[:, 2].astype(np.float32), mode="lines",
            line=dict(color=colour_of(name, i), width=6), name=nm, legendgroup=f"path-{i}", customdata=custom,
            hovertemplate=(f"<b>{nm}</b><br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m"
                           "<br>arc length %{customdata[0]:.1f} m<br>heading %{customdata[1]:.1f}°"
                           "<br>pitch %{customdata[2]:.1f}°<br>clearance %{customdata[3]:.2f} m<extra></extra>"),
            meta={"role": "path", "planner": str(name)}))
        W = np.asarray(result.waypoints, dtype=np.float64).reshape(-1, 3)
        if len(W):
            W = W[decimate(len(W), MAX_PATH_POINTS)]
            traces.append(go.Scatter3d(
                x=W[:, 0].astype(np.float32), y=W[:, 1].astype(np.float32), z=W[:, 2].astype(np.float32),
                mode="markers", marker=dict(size=2.5, color=colour_of(name, i)), name="waypoints",
                legendgroup="waypoints", showlegend=first_wp, visible="legendonly",
                hovertemplate=f"{nm} waypoint<br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m<extra></extra>",
                meta={"role": "waypoints", "planner": str(name)}))
            first_wp = False
    for name, colour, P, k, tr in flown_series(runs, flown):
        custom = np.column_stack([np.asarray(tr.t)[k], np.degrees(np.mod(np.asarray(tr.eta)[k, 3], 2 * np.pi)),
                                  finite_or_nan(tr.cross_track_error_m)[k]]).astype(np.float32)
        nm = pesc(f"{name} flown")
        traces.append(go.Scatter3d(
            x=P[k, 0].astype(np.float32), y=P[k, 1].astype(np.float32), z=P[k, 2].astype(np.float32), mode="lines",
            line=dict(color=colour, width=3, dash="dash"), name=nm, legendgroup=f"flown-{i}", customdata=custom,
            hovertemplate=(f"<b>{nm}</b><br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m<br>t %{{customdata[0]:.1f}} s"
                           "<br>heading %{customdata[1]:.1f}°<br>cross-track %{customdata[2]:.2f} m<extra></extra>"),
            meta={"role": "flown", "planner": str(name)}))
    return traces


def goal_region_trace(problem) -> Any:
    """A translucent mesh of the problem's goal region (meta role ``goal_region``); None for a point goal."""
    region = getattr(problem, "goal_region", None)
    if region is None:
        return None
    V, T = region.mesh()
    tr = _mesh_trace(V, T, "goal region", "#d62728", "goal_region", True, pesc(f"goal region: {region.describe()}"),
                     opacity=0.25)
    tr.meta = {"role": "goal_region", "kind": region.kind}
    return tr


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

    paths = paths if paths is not None else paths_of(setup, runs)
    fig = go.Figure(_scene_traces(setup, runs, flown, paths, field))
    fig.update_layout(**_scene_layout(setup, height))
    return fig



def mesh_trace(V, T, name, colour, legendgroup, showlegend, hover, opacity=1.0, **kw):
    """A plotly ``Mesh3d`` of vertices ``V`` and triangles ``T`` in the report's lighting (for other pages)."""
    return _mesh_trace(V, T, name, colour, legendgroup, showlegend, hover, opacity, **kw)


def terrain_trace(world):
    """The seabed surface of a terrain world, coloured by depth (for other pages)."""
    return _terrain_trace(world)


def scene_layout(setup, height: int) -> dict:
    """The 3D scene's layout (axes over the world, camera, legend) of :func:`scene_figure`."""
    return _scene_layout(setup, height)
