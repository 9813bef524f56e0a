"""The HTML page of a flight with replanning: prior map, truth, sensed obstacles, each replan over time.

One 3D scene with a slider: step *k* shows the flown track up to the *k*-th replan and the path the
vehicle then followed; the last step shows the whole flight. The prior map's obstacles are grey, the
truth's red and translucent (what the map got wrong is where they differ), the sensed voxels are
points coloured by height.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..formatting import fmt_value
from ..outputs import write_text
from .html_report import figure_div, page_html
from .report_common import OBSTACLE_COLOUR, decimate, esc, pesc
from .report_scene import goal_region_trace, mesh_trace, scene_layout, terrain_trace

#: At most this many sensed voxels are drawn.
MAX_SENSED_POINTS = 20_000
#: At most this many points per drawn path.
MAX_POINTS = 1500


def _line(P: np.ndarray, name: str, colour: str, width: int, dash: str | None, visible: bool, group: str,
          role: str) -> Any:
    import plotly.graph_objects as go

    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    k = decimate(len(P), MAX_POINTS) if len(P) else np.zeros(0, dtype=np.int64)
    return go.Scatter3d(x=P[k, 0].astype(np.float32), y=P[k, 1].astype(np.float32), z=P[k, 2].astype(np.float32),
                        mode="lines", line=dict(color=colour, width=width, dash=dash), name=pesc(name),
                        legendgroup=group, visible=visible,
                        hovertemplate=f"{pesc(name)}<br>x %{{x:.1f}} m, y %{{y:.1f}} m, z %{{z:.1f}} m<extra></extra>",
                        meta={"role": role})


def replan_figure(setup: Any, truth: Any, flight: Any, height: int = 760) -> Any:
    """The plotly figure (see the module docs)."""
    import plotly.graph_objects as go

    from ..sensing import SensedVoxels

    traces: list = []
    prior = [ob for ob in setup.world.obstacles if not isinstance(ob, SensedVoxels)]
    for n, ob in enumerate(prior):
        V, T = ob.mesh()
        traces.append(mesh_trace(V, T, f"prior map ({len(prior)})", OBSTACLE_COLOUR, "prior", n == 0,
                                 pesc(f"prior obstacle {n + 1}: {ob.describe()}"), opacity=0.55))
    for n, ob in enumerate(truth.obstacles):
        V, T = ob.mesh()
        traces.append(mesh_trace(V, T, f"truth ({len(truth.obstacles)})", "#d62728", "truth", n == 0,
                                 pesc(f"real obstacle {n + 1}: {ob.describe()}"), opacity=0.25))
    if setup.world.terrain is not None:
        traces.append(terrain_trace(setup.world))
    S = np.asarray(flight.sensed_points_m, dtype=np.float64).reshape(-1, 3)
    if len(S):
        S = S[decimate(len(S), MAX_SENSED_POINTS)]
        traces.append(go.Scatter3d(x=S[:, 0].astype(np.float32), y=S[:, 1].astype(np.float32),
                                   z=S[:, 2].astype(np.float32), mode="markers", name=f"sensed ({len(S)} voxels shown)",
                                   marker=dict(size=1.6, color=S[:, 2].astype(np.float32), colorscale="Plasma"),
                                   hovertemplate="sensed voxel<br>x %{x:.1f}, y %{y:.1f}, z %{z:.1f} m<extra></extra>",
                                   meta={"role": "sensed"}))
    region = goal_region_trace(setup.problem)
    if region is not None:
        traces.append(region)
    for label, p, colour in (("start", setup.problem.start_m, "#2ca02c"), ("goal", setup.problem.goal_m, "#d62728")):
        traces.append(go.Scatter3d(x=[p[0]], y=[p[1]], z=[p[2]], mode="markers+text", text=[label],
                                   marker=dict(size=7, color=colour, line=dict(color="black", width=1)), name=label,
                                   meta={"role": label}))
    fixed = len(traces)
    traces.append(_line(flight.prior_plan.samples, "prior plan", "#1f77b4", 4, "dash", True, "prior-plan", "prior_plan"))
    events = list(flight.events)
    pos = np.asarray(flight.eta[:, :3])
    t = np.asarray(flight.t)
    cuts = [0] + [int(np.searchsorted(t, e.t_s, side="right")) for e in events] + [len(t)]
    for k in range(len(cuts) - 1):  # the flown track between replans
        traces.append(_line(pos[max(cuts[k] - 1, 0):cuts[k + 1]], f"flown {k}", "#111111", 5, None, True, "flown",
                            "flown"))
    for k, e in enumerate(events):
        traces.append(_line(e.samples, f"replan {k + 1} at t = {e.t_s:.1f} s", "#ff7f0e", 4, None, k == len(events) - 1,
                            "replans", "replan"))
    n_flown = len(cuts) - 1
    steps = []
    for k in range(len(events) + 1):  # step k: flown up to replan k, the path then followed
        vis = [True] * fixed + [k == 0] + [j < k for j in range(n_flown)] + [j == k - 1 for j in range(len(events))]
        label = "prior plan" if k == 0 else f"replan {k} (t = {events[k - 1].t_s:.1f} s)"
        steps.append(dict(method="restyle", args=[{"visible": vis}], label=label))
    steps.append(dict(method="restyle", args=[{"visible": [True] * len(traces)}], label="all"))
    fig = go.Figure(traces)
    fig.update_layout(**scene_layout(setup, height))
    fig.update_layout(sliders=[dict(active=len(steps) - 1, steps=steps, currentvalue=dict(prefix="showing: "),
                                    pad=dict(t=10))])
    return fig


def write_replan_report(path: str | Path, setup: Any, truth: Any, flight: Any, option: str = "--html") -> Path:
    """Write the page of one flight with replanning (atomically)."""
    d = flight.to_dict()
    rt = d["replan_time_s"]
    facts = (f"<p>{esc(setup.scenario.name)}: {'reached the goal' if d['reached_goal'] else esc('failed: ' + d['reason'])}"
             f"; collided with the truth: {'yes' if d['collided'] else 'no'}; min clearance to the truth "
             f"{esc(fmt_value(d['min_clearance_flown_m'], ' m'))}; replans {d['replans']}"
             + (f" (p50 {esc(fmt_value(rt['p50'], ' s', 3))}, p95 {esc(fmt_value(rt['p95'], ' s', 3))})" if d["replans"] else "")
             + f"; distance flown {esc(fmt_value(d['distance_flown_m'], ' m', 1))}.</p>")
    body = facts + figure_div(replan_figure(setup, truth, flight), "ftastar-replan")
    return write_text(path, page_html(f"Replanning: {setup.scenario.name}", "prior map, truth, sensed, replans", body),
                      option)
