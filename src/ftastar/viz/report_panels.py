"""The report's 2D parts: profiles along the path, the metrics and tracking tables, the scenario facts."""

from __future__ import annotations

import math

import numpy as np

from ..formatting import fmt_table
from .report_common import colour_of, esc, finite_or_nan, flown_series, paths_of, pesc


# ============================================================================ 2D panels
def profile_figure(setup, runs: dict, flown: dict | None = None, height: int = 640, paths=None):
    """Heading, pitch and clearance against arc length, one line per planner (flown runs dashed)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    paths = paths if paths is not None else paths_of(setup, runs)
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                        subplot_titles=("heading angle along the path", "pitch angle along the path",
                                        "clearance to the nearest obstacle surface"))
    for i, name in enumerate(runs):
        pd = paths.get(name)
        if pd is None:
            continue
        k = pd.keep
        nm = pesc(name)
        colour = colour_of(name, i)
        for row, y, unit in ((1, pd.heading_deg, "°"), (2, pd.pitch_deg, "°"), (3, pd.clearance, " m")):
            fig.add_trace(go.Scatter(
                x=pd.s[k].astype(np.float32), y=np.asarray(y)[k].astype(np.float32), mode="lines",
                line=dict(color=colour, width=2), name=nm, legendgroup=f"path-{i}", showlegend=row == 1,
                hovertemplate=f"{nm}<br>s %{{x:.1f}} m<br>%{{y:.2f}}{unit}<extra></extra>",
                meta={"role": "profile", "planner": str(name), "row": row}), row=row, col=1)
    for name, colour, P, k, tr in flown_series(runs, flown):
        s = np.asarray(tr.progress_m)[k]
        clear = finite_or_nan(setup.world.clearance(P[k]))
        nm = pesc(f"{name} flown")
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


#: Columns shown for a failed run too (what the search did).
_ALWAYS_SHOWN = ("nodes", "search time (s)", "total time (s)")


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
    head = "".join(f'<th title="{esc(t)}">{esc(h)}</th>' for h, t, _, _ in _METRIC_COLUMNS)
    rows = []
    for i, (name, (result, metrics)) in enumerate(runs.items()):
        m = _metrics_for(setup, result, metrics)
        status = "found" if result.found else (result.status + (f": {result.message}" if result.message else ""))
        cells = "".join(f"<td>{esc(fmt_table(get(result, m), nd))}</td>" if result.found or h in _ALWAYS_SHOWN
                        else "<td>–</td>" for h, _, get, nd in _METRIC_COLUMNS)
        rows.append(f'<tr><th scope="row"><span class="swatch" style="background:{esc(colour_of(name, i))}"></span>'
                    f'{esc(name)}</th><td class="{"ok" if result.found else "fail"}">{esc(status)}</td>{cells}</tr>')
    return ('<table class="metrics"><thead><tr><th>planner</th><th>success</th>' + head + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>")


def tracking_table_html(runs: dict, flown: dict) -> str:
    """The flight metrics of every flown planner (the ``track`` JSON's numbers) as an HTML table."""
    cols = (("reached goal", "reached_goal", 0), ("reason", "reason", 0), ("time to goal (s)", "time_to_goal_s", 1),
            ("max cross-track (m)", "max_cross_track_error_m", 2), ("rms cross-track (m)", "rms_cross_track_error_m", 2),
            ("min clearance flown (m)", "min_clearance_flown_m", 2), ("first contact (s)", "collision_time_s", 1),
            ("goal miss (m)", "goal_miss_m", 2), ("time at yaw-rate limit (s)", "max_yaw_rate_saturation_s", 1),
            ("heading oscillation (deg)", "heading_oscillation_deg", 2), ("flown distance (m)", "flown_distance_m", 1),
            ("energy (J)", "energy_j", 0))
    rows = []
    names = list(runs)
    for i, (name, tr) in enumerate(flown.items()):
        if tr is None:
            continue
        cells = []
        for _, attr, nd in cols:
            v = getattr(tr, attr, None)
            cells.append(f"<td>{esc(v if isinstance(v, str) else fmt_table(v, nd))}</td>")
        colour = colour_of(name, names.index(name) if name in names else i)
        rows.append(f'<tr><th scope="row"><span class="swatch" style="background:{esc(colour)}"></span>'
                    f'{esc(name)}</th>{"".join(cells)}</tr>')
    if not rows:
        return ""
    head = "".join(f"<th>{esc(h)}</th>" for h, _, _ in cols)
    return ('<h3>Closed-loop tracking (LOS guidance + PID on the vehicle model)</h3><table class="metrics">'
            f"<thead><tr><th>planner</th>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")


def facts_html(setup) -> str:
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
    return '<dl class="facts">' + "".join(f"<dt>{esc(k)}</dt><dd>{esc(v)}</dd>" for k, v in items) + "</dl>"

