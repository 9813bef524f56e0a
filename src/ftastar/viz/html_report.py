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

from pathlib import Path

from ..outputs import write_text
from .report_common import (
    CYLINDER_SEGMENTS,
    FIELD_LEVELS,
    FIELD_MAX_CELLS,
    MAX_PATH_POINTS,
    OBSTACLE_COLOUR,
    PLOTLY_CONFIG,
    SPHERE_SEGMENTS,
    TERRAIN_MAX_CELLS,
    VOXEL_MESH_MAX_CELLS,
    VOXEL_MESH_MAX_FACES,
    PathData,
    arc_length,
    corner_samples,
    decimate,
    esc,
    paths_of,
)
from .report_panels import facts_html, metrics_table_html, profile_figure, tracking_table_html
from .report_scene import field_samples, obstacle_mesh, scene_figure, voxel_surface_mesh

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
"""  # noqa: E501

_HELP = ("Legend: click an entry to show or hide that layer, double-click to show it alone. "
         "The safety field isosurfaces and the waypoints start hidden. Hover a path for position, arc length, "
         "heading (from +x, counter-clockwise), pitch and clearance at that sample.")


def _figure_div(fig, div_id: str) -> str:
    import plotly.io as pio

    out = pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=div_id, config=PLOTLY_CONFIG,
                      default_width="100%", default_height=f"{fig.layout.height or 600}px")
    # plotly's JSON encoder escapes '<', '>' and '/' inside strings; keep the guarantee explicit
    body = out.split("<script", 1)[1] if "<script" in out else ""
    inner = body.split(">", 1)[1].rsplit("</script>", 1)[0] if body else ""
    if "</script" in inner.lower() or "<!--" in inner:
        raise RuntimeError("figure data would break out of its <script> element")  # pragma: no cover
    return out


def _section_html(k: int, setup, runs: dict, flown: dict | None, field: bool) -> str:
    paths = paths_of(setup, runs)
    sc = setup.scenario
    parts = [f'<section class="scenario" id="scenario-{k}"><h2>{esc(sc.name)}</h2>']
    if sc.description:
        parts.append(f'<p class="desc">{esc(sc.description)}</p>')
    parts.append(facts_html(setup))
    parts.append(f'<p class="help">{esc(_HELP)}</p>')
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


def page_html(title: str, subtitle: str, body: str) -> str:
    """A self-contained page (plotly.js inline, the report's style) around ``body`` (HTML, escaped by the caller)."""
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{esc(title)}</title>\n<style>{_CSS}</style>\n"
        '<script type="text/javascript">window.PlotlyConfig = {MathJaxConfig: "local"};</script>\n'
        f'<script type="text/javascript">{_plotly_js()}</script>\n'
        f"</head>\n<body>\n<header><h1>{esc(title)}</h1><p>{esc(subtitle)}</p></header>\n<main>\n"
        + body + "\n</main>\n</body>\n</html>\n"
    )


def figure_div(fig, div_id: str) -> str:
    """One plotly figure as an HTML ``<div>`` + ``<script>`` (no plotly.js; for :func:`page_html`)."""
    return _figure_div(fig, div_id)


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
        nav = "<nav><ul>" + "".join(f'<li><a href="#scenario-{k}">{esc(n)}</a></li>' for k, n in enumerate(names)) \
              + "</ul></nav>"
    return page_html(title, subtitle, f"{nav}\n" + "\n".join(body))


def write_report(path, setup_or_sections, runs: dict | None = None, flown: dict | None = None, *,
                 title: str | None = None, field: bool = True, option: str = "--html") -> Path:
    """Write a self-contained interactive HTML report and return its path.

    Call either as ``write_report(path, setup, {planner: (PlanResult, metrics)}, flown={planner: TrackResult})``
    for one scenario, or ``write_report(path, [(setup, runs, flown), ...])`` for one section per
    scenario (``flown`` may be omitted or None).  ``metrics`` is the dict of
    :func:`ftastar.pipeline.run` (or ``result_json``); None computes it.  ``field=False``
    leaves out the safety-field layer.  The file is written atomically (see
    :mod:`ftastar.outputs`); a destination that cannot be written is an InputError
    naming ``option``.
    """
    text = report_html(setup_or_sections, runs, flown, title=title, field=field)
    return write_text(path, text, option)


__all__ = [
    "CYLINDER_SEGMENTS",
    "FIELD_LEVELS",
    "FIELD_MAX_CELLS",
    "MAX_PATH_POINTS",
    "OBSTACLE_COLOUR",
    "SPHERE_SEGMENTS",
    "TERRAIN_MAX_CELLS",
    "VOXEL_MESH_MAX_CELLS",
    "VOXEL_MESH_MAX_FACES",
    "PathData",
    "arc_length",
    "corner_samples",
    "decimate",
    "facts_html",
    "field_samples",
    "metrics_table_html",
    "obstacle_mesh",
    "paths_of",
    "profile_figure",
    "report_html",
    "scene_figure",
    "tracking_table_html",
    "voxel_surface_mesh",
    "write_report",
]

