"""The interactive HTML report: content, decimation, escaping, and the page in a real (headless) browser."""

import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ftastar.pipeline import prepare, run
from ftastar.viz import html_report as H
from ftastar.world.grid import VoxelGrid
from ftastar.world.scenario import scenario_from_dict

EVIL = "<script>window.__pwned=1</script>"


def small_scenario(name="small-report", description="A 60 x 50 x 40 m test world with four obstacles."):
    return scenario_from_dict({
        "name": name, "description": description,
        "world": {"size": [60, 50, 40], "resolution": 1.0, "obstacles": [
            {"type": "sphere", "center": [20, 18, 15], "radius": 7},
            {"type": "box", "min": [30, 22, 8], "max": [38, 42, 32]},
            {"type": "cylinder", "center": [46, 30], "radius": 5, "z_min": 0, "z_max": 40},
            {"type": "ellipsoid", "center": [14, 36, 26], "radii": [6, 8, 5]}]},
        "start": [5, 5, 5], "goal": [55, 45, 34]})


@pytest.fixture(scope="module")
def small():
    """The small world, three planners that find a path, one capped so it does not, one flown run."""
    from ftastar.vehicle import simulate_tracking

    setup = prepare(small_scenario())
    runs = {name: run(setup, name) for name in ("astar", "ft-astar", "ft-astar-risk")}
    runs["astar-capped"] = run(setup, "astar", {"max_expansions": 5})
    assert [r.found for r, _ in runs.values()] == [True, True, True, False]
    astar = runs["astar"][0]
    flown = {"astar": simulate_tracking(setup.vehicle, astar.samples, clearance_fn=setup.world.clearance)}
    return setup, runs, flown


@pytest.fixture(scope="module")
def small_report(small, tmp_path_factory):
    setup, runs, flown = small
    path = tmp_path_factory.mktemp("report") / "small.html"
    H.write_report(path, setup, runs, flown=flown)
    return path


@pytest.fixture(scope="module")
def evil_report(small, tmp_path_factory):
    """Two sections (list form); the first scenario's name and description, and a planner name, are hostile."""
    setup, runs, _flown = small
    evil = prepare(small_scenario(name=EVIL, description=f"desc </script><script>window.__pwned=2</script> & {EVIL}"))
    evil_runs = {"<img src=x onerror='window.__pwned=3'>": runs["astar"]}
    path = tmp_path_factory.mktemp("report") / "evil.html"
    H.write_report(path, [(evil, evil_runs), (setup, {"astar": runs["astar"]}, None)])
    return path


def _roles(fig):
    out = {}
    for t in fig.data:
        role = (t.meta or {}).get("role")
        out[role] = out.get(role, 0) + 1
    return out


# ------------------------------------------------------------------ content (no browser)
def test_report_is_self_contained_and_complete(small_report):
    text = small_report.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    # plotly.js inline, nothing fetched from the network
    assert "Plotly.newPlot" in text and len(text) > 3_000_000
    assert not re.search(r"<script[^>]*\bsrc=", text), "no external scripts"
    assert "<link" not in text and "@import" not in text
    for header in ("distance (m)", "nodes", "search time (s)", "min clearance (m)", "mean clearance (m)",
                   "risk integral", "waypoints", "max turn (deg)", "max curvature (1/m)", "max pitch (deg)",
                   "success", "max cross-track (m)"):
        assert f">{header}</th>" in text, header
    assert "astar-capped" in text and "limit" in text  # the failed run is a table row with its status
    assert 'id="ftastar-scene-0"' in text and 'id="ftastar-profile-0"' in text


def test_scene_has_every_layer(small):
    setup, runs, flown = small
    fig = H.scene_figure(setup, runs, flown)
    roles = _roles(fig)
    assert roles["obstacle"] == 4 and {t.meta["kind"] for t in fig.data if t.meta["role"] == "obstacle"} == \
        {"sphere", "box", "cylinder", "ellipsoid"}
    assert roles["path"] == 3 and roles["flown"] == 1 and roles["start"] == 1 and roles["goal"] == 1
    assert roles["field"] == 1
    field = next(t for t in fig.data if t.meta["role"] == "field")
    assert field.visible == "legendonly" and field.type == "isosurface"
    assert all(n <= H.FIELD_MAX_CELLS for n in field.meta["shape"])
    path = next(t for t in fig.data if t.meta["role"] == "path")
    assert "heading" in path.hovertemplate and "clearance" in path.hovertemplate and " m" in path.hovertemplate
    # hover data: arc length, heading, pitch, clearance per drawn point
    assert np.asarray(path.customdata).shape == (len(path.x), 4)
    res = runs[path.meta["planner"]][0]
    clear = np.asarray(path.customdata)[:, 3]
    assert abs(np.nanmin(clear) - setup.world.clearance(res.samples).min()) < 0.5
    assert fig.layout.scene.xaxis.title.text == "x (m)" and fig.layout.scene.zaxis.title.text == "z (m)"
    prof = H.profile_figure(setup, runs, flown)
    assert sum(1 for t in prof.data if t.meta["role"] == "profile") == 3 * 3  # heading, pitch, clearance
    assert sum(1 for t in prof.data if t.meta["role"] == "profile-flown") == 2


def test_obstacle_meshes_are_closed_and_small():
    from ftastar.world.obstacles import Box, Cylinder, Ellipsoid, Sphere

    for ob in (Sphere((0, 0, 0), 3.0), Ellipsoid((1, 2, 3), (4, 5, 6)), Box((0, 0, 0), (1, 2, 3)),
               Cylinder((5, 5), 2.0, -1.0, 4.0)):
        V, T = H.obstacle_mesh(ob)
        assert len(V) <= 2000 and T.min() >= 0 and T.max() < len(V)
        # every vertex lies on the surface (signed distance ~ 0)
        d = ob.signed_distance(V[:, 0], V[:, 1], V[:, 2])
        assert np.abs(d).max() < 1e-6, ob.kind
    V, T = H.obstacle_mesh(Box((0, 0, 0), (1, 2, 3)))
    assert len(V) == 8 and len(T) == 12
    # closed: every edge is shared by exactly two triangles
    edges = np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts) == {2}


def test_voxel_surface_mesh():
    grid = VoxelGrid((0, 0, 0), (1, 1, 1), (4, 4, 4))
    b = np.zeros((4, 4, 4), bool)
    b[1, 1, 1] = True
    V, T, f = H.voxel_surface_mesh(b, grid)
    assert f == 1 and len(V) == 8 and len(T) == 12
    assert np.allclose(V.min(0), 1) and np.allclose(V.max(0), 2)
    b[2, 1, 1] = True  # two voxels side by side: the shared face disappears
    V, T, f = H.voxel_surface_mesh(b, grid)
    assert len(V) == 12 and len(T) == 20
    # a noisy 200^3 map is pooled until the mesh is small
    rng = np.random.default_rng(0)
    big = rng.random((200, 200, 200)) < 0.02
    V, T, f = H.voxel_surface_mesh(big, VoxelGrid((0, 0, 0), (1, 1, 1), big.shape))
    assert len(T) <= 2 * H.VOXEL_MESH_MAX_FACES and f >= 3
    assert V.max() <= 200 + 1e-9


def test_long_paths_are_decimated_keeping_corners():
    n = 50_000
    idx = H.decimate(n, H.MAX_PATH_POINTS, keep=np.array([10, 20_000, 49_000]))
    assert len(idx) <= H.MAX_PATH_POINTS and idx[0] == 0 and idx[-1] == n - 1
    assert {10, 20_000, 49_000} <= set(idx.tolist()) and np.all(np.diff(idx) > 0)
    S = np.zeros((101, 3))
    S[:51, 0] = np.arange(51)
    S[50:, 0] = 50
    S[50:, 1] = np.arange(51)
    assert H.corner_samples(S).tolist() == [50]


def test_strings_are_escaped(evil_report):
    text = evil_report.read_text(encoding="utf-8")
    assert EVIL not in text and "window.__pwned=2</script>" not in text
    assert "<img src=x" not in text  # only as &lt;img ... (HTML) or \u003cimg ... (JSON)
    assert "&lt;script&gt;window.__pwned=1&lt;/script&gt;" in text  # shown, escaped, in the page
    # inside the embedded plotly JSON no '</' survives (plotly escapes '<', '>' and '/')
    for block in re.findall(r"Plotly\.newPlot\((.*?)\)\s*};?\s*</script>", text, flags=re.S):
        assert "</" not in block and "<img" not in block
    assert text.count('<section class="scenario"') == 2 and 'href="#scenario-1"' in text


def test_write_report_rejects_bad_calls(small, tmp_path):
    setup, _runs, _ = small
    with pytest.raises(ValueError):
        H.write_report(tmp_path / "x.html", setup)
    with pytest.raises(ValueError):
        H.write_report(tmp_path / "x.html", [(setup,)])


@pytest.mark.slow
def test_cli_plan_html(tmp_path):
    import subprocess

    import yaml

    sc = small_scenario().model_dump(mode="json", exclude={"source_path"})
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(sc))
    out = tmp_path / "cli.html"
    r = subprocess.run([sys.executable, "-m", "ftastar.cli.main", "plan", str(p), "--html", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 3_000_000 and "Plotly.newPlot" in out.read_text(encoding="utf-8")
    out = tmp_path / "track.html"
    r = subprocess.run([sys.executable, "-m", "ftastar.cli.main", "track", str(p), "--planner", "astar",
                        "--planner", "ft-astar", "--html", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 4), r.stderr  # 4: the vehicle did not reach the goal (still a report)
    text = out.read_text(encoding="utf-8")
    assert "Closed-loop tracking" in text and text.count('"role":"flown"') == 2


@pytest.mark.slow
def test_paper10_report_is_small(tmp_path):
    setup = prepare("paper-10")
    runs = {name: run(setup, name) for name in ("astar", "ft-astar", "improved-ft-astar")}
    path = H.write_report(tmp_path / "paper10.html", setup, runs)
    size = path.stat().st_size
    print(f"paper-10 report: {size / 1e6:.2f} MB")
    assert size < 10_000_000


# ------------------------------------------------------------------ in a real browser
@pytest.fixture(scope="module")
def browser():
    import browser as B

    exe = B.find_chromium()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium, or set FTASTAR_CHROMIUM)")
    return B


def _load(B, path, **kw):
    try:
        return B.load_report(path, **kw)
    except B.BrowserUnavailable as err:
        pytest.skip(f"chromium is installed but cannot be launched: {err}")


def _toggle_field(page):
    """Click the safety-field legend entry; return that trace's visibility afterwards."""
    page.locator("#ftastar-scene-0 .legend .traces", has_text="safety field").first.locator(".legendtoggle").click(
        force=True)
    page.wait_for_timeout(1500)
    return page.evaluate("""() => {
        const d = document.querySelectorAll('.js-plotly-plot')[0];
        return d.data.filter(t => t.meta && t.meta.role === 'field').map(t => t.visible === undefined ? true : t.visible);
    }""")


@pytest.mark.browser
def test_report_in_browser(browser, small_report):
    rep = _load(browser, small_report, actions=_toggle_field)
    if rep.method == "cli":  # playwright could not drive chromium: the DOM after scripts and a screenshot
        assert "js-plotly-plot" in rep.text and "gl-container" in rep.text
    else:
        assert rep.page_errors == [] and rep.console_errors == []
        assert rep.network == [], "the report opens without network"
        assert len(rep.plots) == 2
        scene = rep.plots[0]
        assert scene["webgl"], "the 3D scene has a WebGL canvas"
        assert len(rep.traces(0, "path")) == 3
        assert len(rep.traces(0, "flown")) == 1 and len(rep.traces(0, "obstacle")) == 4
        assert all(1 < (t["npts"] or 0) <= H.MAX_PATH_POINTS for t in rep.traces(0, "path"))
        assert rep.actions == [True], "the safety-field layer switches on from the legend"
        assert "astar-capped" in rep.text and "found" in rep.text
    stats = browser.png_stats(rep.screenshot)
    assert stats["std"] > 20 and stats["colours"] > 200, stats


@pytest.mark.browser
def test_hostile_names_do_not_run(browser, evil_report):
    legend = "() => Array.from(document.querySelectorAll('#ftastar-scene-0 .legendtext')).map(e => e.textContent)"
    rep = _load(browser, evil_report, screenshot=False, actions=lambda page: page.evaluate(legend))
    if rep.method == "cli":
        assert "<script>window.__pwned" not in rep.text and "&lt;script&gt;window.__pwned=1" in rep.text
        return
    assert rep.pwned == "undefined"
    assert rep.page_errors == []
    assert EVIL in rep.text  # the scenario name is shown as text
    assert len(rep.plots) == 4  # two sections: scene + profiles each
    names = [t["name"] for t in rep.plots[0]["traces"] if (t.get("meta") or {}).get("role") == "path"]
    assert names == ["&lt;img src=x onerror='window.__pwned=3'&gt;"]
    assert "<img src=x onerror='window.__pwned=3'>" in rep.actions  # the legend shows it literally


def test_tracking_table_shows_the_flight_failure_and_oscillation_metrics():
    from types import SimpleNamespace

    from ftastar.viz.report_panels import tracking_table_html

    tr = SimpleNamespace(reached_goal=False, reason="collision", time_to_goal_s=None, max_cross_track_error_m=10.32,
                         rms_cross_track_error_m=3.39, min_clearance_flown_m=-2.77, collision_time_s=121.6,
                         goal_miss_m=None, max_yaw_rate_saturation_s=15.1, heading_oscillation_deg=0.48,
                         flown_distance_m=640.0, energy_j=72500.0)
    html = tracking_table_html({"astar": None}, {"astar": tr})
    for head in ("first contact (s)", "goal miss (m)", "time at yaw-rate limit (s)", "heading oscillation (deg)"):
        assert f"<th>{head}</th>" in html
    for value in ("121.6", "15.1", "0.48", "collision", "-2.77"):
        assert value in html, value
