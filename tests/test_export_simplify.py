"""``--export-tolerance``: Douglas-Peucker simplification of exported tracks, checked against oracles.

The distance oracle samples each kept segment densely (no projection formula); the count oracle is
the closed-form sagitta of a circular arc: a chord of an arc of radius R deviates from it by
R (1 - cos(phi / 2)) over an angle phi, so no polyline within the tolerance has fewer chords than
the arc's angle over the largest phi that the tolerance allows.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
import yaml

from contract import assert_contract, run_cli
from ftastar.export import ExportTrack
from ftastar.export.simplify import simplify_indices


def _dense_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray, n: int = 4001) -> np.ndarray:
    """Distance of each point to the segment a-b, as the minimum over n points along it."""
    S = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    return np.sqrt(((points[:, None, :] - S[None, :, :]) ** 2).sum(-1)).min(axis=1)


def _check_within(P: np.ndarray, idx: np.ndarray, tol: float) -> float:
    worst = 0.0
    for a, b in itertools.pairwise(idx.tolist()):
        if b - a > 1:
            # the dense sampling over-estimates by at most half its spacing
            slack = 0.5 * float(np.linalg.norm(P[b] - P[a])) / 4000
            d = _dense_distance(P[a + 1:b], P[a], P[b])
            worst = max(worst, float(d.max()) - slack)
    assert worst <= tol + 1e-9
    return worst


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("tol", [0.05, 0.5, 3.0])
def test_every_dropped_sample_is_within_the_tolerance_of_the_kept_polyline(seed, tol):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 400))
    # a smooth random curve plus jitter: turns, climbs and near-straight stretches
    t = np.linspace(0.0, 1.0, n)
    P = np.column_stack([100 * t, 30 * np.sin(6 * t + seed), 10 * np.cos(3 * t)]) + rng.normal(0, 0.05, (n, 3))
    keep = rng.random(n) < 0.03
    idx = simplify_indices(P, tol, keep)
    assert idx[0] == 0 and idx[-1] == n - 1 and np.all(np.diff(idx) > 0)
    assert set(np.flatnonzero(keep)) <= set(idx.tolist())
    _check_within(P, idx, tol)


def test_a_straight_line_keeps_its_ends_and_a_point_pair_is_unchanged():
    P = np.linspace([0.0, 0.0, 0.0], [50.0, 20.0, -5.0], 101)
    assert simplify_indices(P, 0.01).tolist() == [0, 100]
    assert simplify_indices(P[:2], 0.01).tolist() == [0, 1]
    assert simplify_indices(P[:1], 0.01).tolist() == [0]


@pytest.mark.parametrize("radius, tol", [(12.1, 0.1), (12.1, 0.5), (50.0, 0.25)])
def test_an_arc_keeps_close_to_the_fewest_chords_the_tolerance_allows(radius, tol):
    angle = 1.5 * math.pi
    phi = np.linspace(0.0, angle, 3000)
    P = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), 0.02 * radius * phi])
    idx = simplify_indices(P, tol)
    _check_within(P, idx, tol)
    fewest = math.ceil(angle / (2.0 * math.acos(1.0 - tol / radius)))  # chords of sagitta <= tol
    chords = len(idx) - 1
    assert fewest <= chords <= 2 * fewest + 1, (chords, fewest)


def _track(n: int = 300) -> ExportTrack:
    t = np.linspace(0.0, 1.0, n)
    xyz = np.column_stack([80 * t, 20 * np.sin(4 * t), 5 + 2 * t])
    speed = np.where(t < 0.4, 1.5, 1.0)
    leg = (t >= 0.7).astype(int)
    wp = np.zeros(n, dtype=bool)
    wp[[0, 50, 120, n - 1]] = True
    return ExportTrack(xyz, 10 * t, speed, np.zeros(n), np.zeros(n), leg, wp, ["a", "b"], "t", None, "plan")


def test_a_simplified_track_keeps_waypoints_speed_changes_and_leg_ends():
    tr = _track()
    s = tr.simplified(0.3)
    assert 2 < len(s) < len(tr) // 3
    kept = {tuple(p) for p in s.xyz}
    for i in np.flatnonzero(tr.waypoint):
        assert tuple(tr.xyz[i]) in kept
    ch = int(np.flatnonzero(np.diff(tr.speed_m_s))[0])
    edge = int(np.flatnonzero(np.diff(tr.leg))[0])
    for i in (ch, ch + 1, edge, edge + 1):
        assert tuple(tr.xyz[i]) in kept
    # every per-sample field is the kept samples' own
    rows = [int(np.flatnonzero((tr.xyz == p).all(1))[0]) for p in s.xyz]
    for name in ("t_s", "speed_m_s", "leg", "waypoint"):
        assert np.array_equal(getattr(s, name), getattr(tr, name)[rows])
    idx = np.array(rows)
    _check_within(tr.xyz, idx, 0.3)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    d = tmp_path_factory.mktemp("simp")
    sc = {"name": "simp", "world": {"size": [60, 40, 20], "resolution": 1.0,
                                    "obstacles": [{"type": "sphere", "center": [30, 20, 10], "radius": 7}]},
          "start": [4, 4, 10], "goal": [56, 36, 12], "datum": {"lat": 43.1, "lon": 5.9},
          "planner": {"name": "improved-ft-astar"}}
    p = d / "simp.yaml"
    p.write_text(yaml.safe_dump(sc))
    return p


def test_cli_export_tolerance_cuts_the_mission_items(scenario, tmp_path):
    full, simple = tmp_path / "full.plan", tmp_path / "simple.plan"
    r = run_cli(["plan", str(scenario), "--quiet", "--export", str(full)])
    assert r.returncode == 0, r.stderr
    r = run_cli(["plan", str(scenario), "--quiet", "--export", str(simple), "--export-tolerance", "0.25"])
    assert r.returncode == 0, r.stderr

    def waypoints(p):
        items = json.loads(p.read_text())["mission"]["items"]
        return [it for it in items if it["command"] == 16]

    n_full, n_simple = len(waypoints(full)), len(waypoints(simple))
    assert 2 <= n_simple < n_full / 5, (n_simple, n_full)


@pytest.mark.parametrize("args, field", [
    (["--export-tolerance", "0", "--export", "x.plan"], "--export-tolerance"),
    (["--export-tolerance", "nan", "--export", "x.plan"], "--export-tolerance"),
    (["--export-tolerance", "-1", "--export", "x.plan"], "--export-tolerance"),
    (["--export-tolerance", "0.5"], "--export-tolerance"),
])
def test_cli_bad_export_tolerance(scenario, tmp_path, args, field):
    args = [str(tmp_path / a) if a.endswith(".plan") else a for a in args]
    assert_contract(run_cli(["plan", str(scenario), *args]), code=2, names=field)
