"""Tests of the 2D Dubins and 3D Dubins (airplane / Vana-Owen) curves.

Oracles
-------
* 2D: OMPL ``DubinsStateSpace`` distances, closed-form lengths, and the
  geometry itself (sampled paths must reach the goal with bounded curvature).
* 3D: OMPL ``VanaOwenStateSpace`` (Moll 2024), whose model is: 3D curvature
  <= 1/rho via a horizontal Dubins path of radius R and an (s, z) Dubins path
  of radius Rv with 1/R^2 + 1/Rv^2 = 1/rho^2, pitch in [-pitch_max,
  pitch_max] and part of the state (0 at both ends here).  OMPL finds R by a
  local search, so its distance is an *upper* bound on that model's optimum:
  our global search must never be longer than it (beyond round-off) and is
  often shorter.  Where it is shorter, OMPL's own building blocks confirm the
  length (the (s, z) Dubins distance at our Rv equals our 3D length), our
  samples are checked independently (3D curvature, pitch, end pose), and the
  length respects rigorous lower bounds.

``ompl`` is a test-only extra; without it the oracle tests are skipped.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftastar.path.dubins import (
    WORDS,
    DubinsPath,
    dubins_length,
    dubins_path,
    dubins_shortest,
    dubins_words,
    wrap_angle,
)
from ftastar.path.dubins3d import (
    Dubins3DPath,
    altitude_case,
    dubins3d_shortest,
    max_curvature_3d,
    max_curvature_and_pitch,
)
from ftastar.path.dubins3d.measure import menger_curvature

TWO_PI = 2.0 * math.pi


@pytest.fixture(scope="module")
def ob():
    try:
        from ompl import base
    except ImportError as exc:  # pragma: no cover - depends on the environment
        pytest.skip(
            f"OMPL Python bindings not importable ({exc}); install the 'ompl' test extra "
            "to run the Dubins oracle comparisons"
        )
    return base


def _angle_err(a, b):
    return abs(math.remainder(a - b, TWO_PI))


# ------------------------------------------------------------------ 2D helpers


def _random_pairs_2d(rng, n):
    """Pose pairs at several scales, plus near-degenerate ones (same pose, straight ahead, ...)."""
    out = []
    for k in range(n):
        rho = float(rng.uniform(0.3, 5.0))
        scale = float(rng.choice([0.3, 1.0, 3.0, 20.0])) * rho
        q0 = (*rng.uniform(-50, 50, 2), rng.uniform(-math.pi, math.pi))
        kind = k % 10
        if kind == 0:  # straight ahead / behind
            d = rng.uniform(-scale, scale)
            q1 = (q0[0] + d * math.cos(q0[2]), q0[1] + d * math.sin(q0[2]), q0[2])
        elif kind == 1:  # tiny displacement, tiny heading change
            q1 = (q0[0] + rng.normal() * 1e-3 * rho, q0[1] + rng.normal() * 1e-3 * rho, q0[2] + rng.normal() * 1e-3)
        elif kind == 2:  # headings wrapped beyond +-pi
            q1 = (q0[0] + rng.uniform(-scale, scale), q0[1] + rng.uniform(-scale, scale), rng.uniform(-10, 10))
        else:
            q1 = (q0[0] + rng.uniform(-scale, scale), q0[1] + rng.uniform(-scale, scale), rng.uniform(-math.pi, math.pi))
        out.append((tuple(map(float, q0)), tuple(map(float, q1)), rho))
    return out


def _se2(space, q):
    s = space.allocState()
    s.setXY(q[0], q[1])
    s.setYaw(q[2])
    return s


# ------------------------------------------------------------------ 2D tests


def test_2d_length_matches_ompl(ob):
    rng = np.random.default_rng(20240601)
    pairs = _random_pairs_2d(rng, 1500)
    worst_rel, worst_end = 0.0, 0.0
    for q0, q1, rho in pairs:
        space = ob.DubinsStateSpace(rho)
        ref = space.distance(_se2(space, q0), _se2(space, q1))
        path = dubins_shortest(q0, q1, rho)
        rel = abs(path.length - ref) / max(ref, rho)
        worst_rel = max(worst_rel, rel)
        assert rel <= 1e-6, (q0, q1, rho, path.word, path.length, ref)
        # the propagated geometry (not the snapped samples) must reach the goal
        end = path.pose_at(path.length)
        err = max(abs(end[0] - q1[0]), abs(end[1] - q1[1]), _angle_err(end[2], q1[2]))
        worst_end = max(worst_end, err)
        assert err <= 1e-6 * max(1.0, rho), (q0, q1, rho, path.word, err)
    assert worst_rel <= 1e-6 and worst_end <= 1e-6


def test_2d_closed_form_cases():
    rho = 2.5
    # straight line
    p = dubins_shortest((1.0, -2.0, 0.3), (1.0 + 7 * math.cos(0.3), -2.0 + 7 * math.sin(0.3), 0.3), rho)
    assert p.length == pytest.approx(7.0, rel=1e-12)
    assert p.word in ("LSL", "RSR", "LSR", "RSL") and p.segment_lengths[1] == pytest.approx(7.0)
    # U-turn: half circle to the left
    p = dubins_shortest((0.0, 0.0, 0.0), (0.0, 2 * rho, math.pi), rho)
    assert p.length == pytest.approx(math.pi * rho, rel=1e-12)
    # quarter turns
    assert dubins_length((0, 0, 0), (rho, rho, math.pi / 2), rho) == pytest.approx(0.5 * math.pi * rho, rel=1e-12)
    assert dubins_length((0, 0, 0), (rho, -rho, -math.pi / 2), rho) == pytest.approx(0.5 * math.pi * rho, rel=1e-12)
    # S-bend offset by 4 rho sideways, same heading: two tangent half circles (LSR, no straight)
    p = dubins_shortest((0.0, 0.0, 0.0), (0.0, 4 * rho, 0.0), rho)
    assert p.length == pytest.approx(TWO_PI * rho, rel=1e-12)
    assert p.word in ("LSR", "LRL") and min(p.segment_lengths) == pytest.approx(0.0, abs=1e-9)
    # a full loop offset: the goal is the start turned once around, i.e. the same pose
    assert dubins_length((3.0, 4.0, 1.0), (3.0, 4.0, 1.0 + TWO_PI), rho) == 0.0


def test_2d_every_word_is_a_valid_path_no_shorter_than_the_optimum():
    rng = np.random.default_rng(7)
    for q0, q1, rho in _random_pairs_2d(rng, 400):
        best = dubins_shortest(q0, q1, rho)
        words = dubins_words(q0, q1, rho)
        assert set(words) == set(WORDS)
        assert words["LSL"] is not None and words["RSR"] is not None  # always exist
        for w, segs in words.items():
            if segs is None:
                assert dubins_path(q0, q1, rho, w) is None
                continue
            assert all(s >= 0.0 for s in segs)
            assert sum(segs) >= best.length - 1e-9 * max(1.0, best.length)
            path = DubinsPath(q0, q1, rho, w, segs)
            end = path.pose_at(path.length)
            err = max(abs(end[0] - q1[0]), abs(end[1] - q1[1]), _angle_err(end[2], q1[2]))
            assert err <= 1e-6 * max(1.0, rho), (w, q0, q1, rho, err)
        assert best.length == pytest.approx(min(sum(s) for s in words.values() if s is not None), abs=1e-12)


def test_2d_samples_spacing_endpoints_and_curvature():
    rng = np.random.default_rng(3)
    for q0, q1, rho in _random_pairs_2d(rng, 300):
        path = dubins_shortest(q0, q1, rho)
        if path.length == 0.0:
            continue
        step = 0.01 * rho
        S = path.sample(step)
        assert S.shape[1] == 3 and len(S) >= 2
        assert np.allclose(S[0], q0, atol=0.0)
        assert abs(S[-1, 0] - q1[0]) <= 1e-9 and abs(S[-1, 1] - q1[1]) <= 1e-9
        assert _angle_err(S[-1, 2], q1[2]) <= 1e-9
        assert np.hypot(*np.diff(S[:, :2], axis=0).T).max() <= step * (1 + 1e-12)
        # numerical curvature of the sampled positions never exceeds 1/rho
        assert menger_curvature(S[:, :2]).max() <= (1.0 / rho) * (1.0 + 1e-6)
        # heading is continuous and agrees with the direction of travel
        assert np.abs(np.diff(S[:, 2])).max() <= step / rho * (1 + 1e-9) + 1e-12
        kap = path.curvature_profile(step)
        assert kap.shape == (len(S),)
        assert set(np.round(kap * rho, 12)) <= {-1.0, 0.0, 1.0}
        assert np.all(np.abs(wrap_angle(path.sample(step, wrap_heading=True)[:, 2])) <= math.pi)


def test_2d_curvature_profile_follows_the_word():
    p = dubins_shortest((0.0, 0.0, 0.0), (0.0, 8.0, 0.0), 1.0)  # LSR with a straight piece
    assert p.word == "LSR"
    a, b, c = p.segment_lengths
    assert p.curvature_at([0.5 * a, a + 0.5 * b, a + b + 0.5 * c]).tolist() == [1.0, 0.0, -1.0]


def test_2d_degenerate_and_invalid_inputs():
    p = dubins_shortest((1.0, 2.0, 0.5), (1.0, 2.0, 0.5), 3.0)
    assert p.length == 0.0 and p.segment_lengths == (0.0, 0.0, 0.0)
    assert p.sample(0.1).shape == (1, 3)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="rho"):
            dubins_shortest((0, 0, 0), (1, 1, 0), bad)
        with pytest.raises(ValueError, match="rho"):
            dubins_words((0, 0, 0), (1, 1, 0), bad)
    with pytest.raises(ValueError, match="step_m"):
        dubins_shortest((0, 0, 0), (5, 1, 0), 1.0).sample(0.0)
    with pytest.raises(ValueError, match="pose"):
        dubins_shortest((0, 0), (5, 1, 0), 1.0)
    with pytest.raises(ValueError, match="word"):
        dubins_path((0, 0, 0), (5, 1, 0), 1.0, "SSS")


# ------------------------------------------------------------------ 3D helpers


def _random_pairs_3d(rng, n):
    """Pose pairs with the climb drawn to hit the low / medium / high case in turn."""
    out = []
    for k in range(n):
        rho = float(rng.uniform(0.5, 3.0))
        pm = float(rng.uniform(0.1, 0.6))
        scale = float(rng.choice([1.0, 3.0, 10.0])) * rho
        x0, y0, z0 = rng.uniform(-20, 20, 3)
        th0 = rng.uniform(-math.pi, math.pi)
        x1, y1 = x0 + rng.uniform(-scale, scale), y0 + rng.uniform(-scale, scale)
        th1 = rng.uniform(-math.pi, math.pi)
        L = dubins_length((x0, y0, th0), (x1, y1, th1), rho)
        u = rng.uniform(0.02, 0.98)
        horizontal = [L * u, L + TWO_PI * rho * u, L + TWO_PI * rho * (1.0 + 3.0 * u)][k % 3]
        z1 = z0 + rng.choice([-1.0, 1.0]) * horizontal * math.tan(pm)
        out.append(((float(x0), float(y0), float(z0), float(th0)), (float(x1), float(y1), float(z1), float(th1)), rho, pm))
    return out


def _vo_state(space, q, pitch=0.0):
    # (copyFromReals crashes in the 2.0.1 bindings; indexing works)
    s = space.allocState()
    s[0], s[1], s[2] = q[0], q[1], q[2]
    s.setYaw(q[3])
    s.setPitch(pitch)
    return s


def _lower_bound(q0, q1, rho, pm):
    """Rigorous lower bound for any path with horizontal curvature <= 1/rho and |pitch| <= pm."""
    h = abs(q1[2] - q0[2])
    L = dubins_length((q0[0], q0[1], q0[3]), (q1[0], q1[1], q1[3]), rho)
    return max(math.hypot(L, h), h / math.sin(pm))


def _check_feasible_3d(path: Dubins3DPath, q0, q1, rho, pm, three_d_curvature: bool):
    step = 0.01 * rho
    S = path.sample(step)
    assert S.shape[1] == 5
    assert np.array_equal(S[0, :4], np.asarray(q0))
    assert np.abs(S[-1, :3] - np.asarray(q1[:3])).max() <= 1e-9
    assert _angle_err(S[-1, 3], q1[3]) <= 1e-9
    # the propagated geometry itself closes (the samples spread <= this round-off)
    raw = path.pose_at(path.length)[0]
    assert np.abs(raw[:3] - np.asarray(q1[:3])).max() <= 1e-6 * max(1.0, rho)
    assert np.linalg.norm(np.diff(S[:, :3], axis=0), axis=1).max() <= step * (1 + 1e-9)
    # length consistency: the polyline is a chord approximation of the curve
    poly = np.linalg.norm(np.diff(S[:, :3], axis=0), axis=1).sum()
    assert poly <= path.length * (1 + 1e-9) and poly >= path.length * (1 - 1e-4)
    # model pitch column within the limit; numerical chord pitch within its O(step^2) error
    assert np.abs(S[:, 4]).max() <= pm * (1 + 1e-12)
    # finite-difference curvature: round-off of the coordinates relative to the
    # sagitta step^2 / (8 R) of a sampled arc bounds its accuracy
    S_c = S.copy()
    S_c[:, :3] -= S_c[:, :3].mean(axis=0)
    kh, pitch = max_curvature_and_pitch(S_c)
    fd_tol = 1e-6 + 64.0 * np.finfo(float).eps * np.abs(S_c[:, :3]).max() * path.horizontal_radius / step**2
    assert pitch <= pm * (1 + 1e-5)
    assert kh <= (1.0 / path.horizontal_radius) * (1 + fd_tol)
    assert path.horizontal_radius >= rho * (1 - 1e-12)
    if three_d_curvature:
        assert S[0, 4] == 0.0 and S[-1, 4] == 0.0
        assert max_curvature_3d(S_c) <= (1.0 / rho) * (1 + fd_tol)


# ------------------------------------------------------------------ 3D tests


def _min_length_at_radius(h, rho, R, pm):
    """Shortest climb of ``h`` possible at horizontal radius ``R`` in the Vana-Owen model."""
    Rv = 1.0 / math.sqrt(1.0 / rho**2 - 1.0 / R**2)
    knee = 2.0 * Rv * (1.0 - math.cos(pm))
    if h >= knee:
        return 2.0 * Rv * pm + (h - knee) / math.sin(pm)
    return 4.0 * Rv * math.asin(math.sqrt(h / (4.0 * Rv)))


def test_3d_vana_owen_against_ompl(ob):
    rng = np.random.default_rng(424242)
    pairs = _random_pairs_3d(rng, 540)
    cases = {"low": 0, "medium": 0, "high": 0}
    excess, shorter, ompl_unusable = [], 0, 0
    for q0, q1, rho, pm in pairs:
        space = ob.VanaOwenStateSpace(rho, pm)
        ompl_path = space.getPath(_vo_state(space, q0), _vo_state(space, q1))
        path = dubins3d_shortest(q0, q1, rho, pm)
        assert path.case == altitude_case(q0, q1, rho, pm)
        cases[path.case] += 1
        _check_feasible_3d(path, q0, q1, rho, pm, three_d_curvature=True)
        h = abs(q1[2] - q0[2])
        assert path.length >= _lower_bound(q0, q1, rho, pm) * (1 - 1e-12)
        # OMPL's own pieces reproduce our length: the (s, z) Dubins path at our
        # vertical radius is our height profile, and the horizontal word is
        # never shorter than OMPL's Dubins optimum at our horizontal radius
        R, Rv, S_h = path.horizontal_radius, path.vertical_radius, path.horizontal_length
        sz = ob.DubinsStateSpace(Rv)
        vert = sz.distance(_se2(sz, (0.0, q0[2], 0.0)), _se2(sz, (S_h, q1[2], 0.0)))
        assert vert == pytest.approx(path.length, rel=1e-6)
        xy = ob.DubinsStateSpace(R)
        hor = path.horizontal
        assert xy.distance(_se2(xy, hor.start), _se2(xy, hor.end)) <= hor.length * (1 + 1e-9) + 1e-9
        # OMPL occasionally fails (no path) or accepts a slightly infeasible climb
        # (root tolerance 1e-4 m): such a length is below the minimum at its own radius
        if ompl_path is None or (
            ompl_path.horizontalRadius_ > rho
            and ompl_path.length() < _min_length_at_radius(h, rho, ompl_path.horizontalRadius_, pm) * (1 - 1e-9)
        ):
            ompl_unusable += 1
            continue
        ref = ompl_path.length()
        excess.append((path.length - ref) / ref)
        if path.length < ref * (1 - 1e-6):
            shorter += 1
    excess = np.asarray(excess)
    assert min(cases.values()) >= 150, cases
    assert ompl_unusable <= 0.10 * len(pairs)
    assert excess.max() <= 1e-6, f"longer than OMPL: max excess {excess.max():.3e}"
    assert np.median(excess) <= 0.01 and excess.max() <= 0.05
    # OMPL's local search is often beaten; make sure the comparison is not vacuous
    assert shorter >= 20


def test_compiled_search_matches_python_formulas():
    """Tripwire for a stale numba cache (numba keys it on dubins3d/kernels.py only).

    If this fails after editing ``dubins.words_core``, delete
    ``src/ftastar/path/dubins3d/__pycache__/kernels.*`` (or touch kernels.py).
    """
    from ftastar.path.dubins import words_core
    from ftastar.path.dubins3d import kernels as d3

    rng = np.random.default_rng(17)
    for _ in range(300):
        a, b = rng.uniform(-7, 7, 2)
        D, rho = rng.uniform(0, 20), rng.uniform(0.2, 5)
        e = 10 ** rng.uniform(-6, 3)
        R = rho * (1 + e)
        ref = [R * sum(w) for w in words_core(a, b, D / R)]
        got = [d3.nb_branch_S(math.log(e), i, 0.0, a, b, D, rho) for i in range(6)]
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * R)
        assert d3.nb_shortest(a, b, D / R) * R == pytest.approx(np.nanmin(ref), rel=1e-12, abs=1e-12 * R)


def test_3d_airplane_model_is_optimal_and_a_lower_bound():
    rng = np.random.default_rng(99)
    exact = 0
    pairs = _random_pairs_3d(rng, 240)
    for q0, q1, rho, pm in pairs:
        air = dubins3d_shortest(q0, q1, rho, pm, model="airplane")
        vo = dubins3d_shortest(q0, q1, rho, pm)
        lb = _lower_bound(q0, q1, rho, pm)
        assert air.length >= lb * (1 - 1e-12)
        if air.length <= lb * (1 + 1e-9):
            exact += 1
            assert vo.length >= air.length * (1 - 1e-12)
        assert vo.length >= lb * (1 - 1e-12)
        _check_feasible_3d(air, q0, q1, rho, pm, three_d_curvature=False)
        assert np.ptp(air.sample(0.1 * rho)[:, 4]) == 0.0  # constant climb angle
    # the closed-form optimum is reached except in length gaps of very close poses
    assert exact >= 0.95 * len(pairs)


def test_3d_cases_and_constructions():
    rho, pm = 2.0, 0.3
    q0 = (0.0, 0.0, 0.0, 0.0)
    L = 30.0
    low = dubins3d_shortest(q0, (L, 0.0, 0.5 * L * math.tan(pm), 0.0), rho, pm)
    assert low.case == "low" and low.n_loops == 0
    # straight climb: 3D length close to the chord, limited only by the pitch arcs
    assert low.length == pytest.approx(math.hypot(L, 0.5 * L * math.tan(pm)), rel=1e-3)
    high = dubins3d_shortest(q0, (L, 0.0, (L + 5 * TWO_PI * rho) * math.tan(pm), 0.0), rho, pm,
                             max_horizontal_radius=2 * rho)
    assert high.case == "high" and high.n_loops >= 2 and high.horizontal_radius <= 2 * rho * (1 + 1e-12)
    _check_feasible_3d(high, q0, high.end, rho, pm, three_d_curvature=True)
    med = dubins3d_shortest(q0, (L, 0.0, (L + 0.5 * TWO_PI * rho) * math.tan(pm), 0.0), rho, pm)
    assert med.case == "medium"
    _check_feasible_3d(med, q0, med.end, rho, pm, three_d_curvature=True)


def test_3d_level_flight_is_the_2d_path():
    q0, q1 = (1.0, 2.0, -3.0, 0.4), (9.0, -4.0, -3.0, 2.5)
    for model in ("vana_owen", "airplane"):
        p = dubins3d_shortest(q0, q1, 1.5, 0.2, model=model)
        assert p.case == "low" and p.climb_angle == 0.0
        assert p.length == pytest.approx(dubins_length((1.0, 2.0, 0.4), (9.0, -4.0, 2.5), 1.5), rel=1e-12)
        S = p.sample(0.05)
        assert np.all(S[:, 2] == -3.0) and np.all(S[:, 4] == 0.0)
    same = dubins3d_shortest(q0, q0, 1.5, 0.2)
    assert same.length == 0.0 and same.sample(0.1).shape == (1, 5)


def test_3d_radius_bound_trades_footprint_for_length():
    rng = np.random.default_rng(5)
    for q0, q1, rho, pm in _random_pairs_3d(rng, 30):
        free = dubins3d_shortest(q0, q1, rho, pm)
        tight = dubins3d_shortest(q0, q1, rho, pm, max_horizontal_radius=1.5 * rho)
        assert tight.horizontal_radius <= 1.5 * rho * (1 + 1e-12)
        assert tight.length >= free.length * (1 - 1e-9)
        _check_feasible_3d(tight, q0, q1, rho, pm, three_d_curvature=True)


def test_3d_invalid_inputs():
    q0, q1 = (0, 0, 0, 0), (10, 0, 3, 0)
    with pytest.raises(ValueError, match="rho"):
        dubins3d_shortest(q0, q1, 0.0, 0.3)
    for bad in (0.0, -0.1, math.pi / 2, math.nan):
        with pytest.raises(ValueError, match="pitch_max"):
            dubins3d_shortest(q0, q1, 1.0, bad)
    with pytest.raises(ValueError, match="model"):
        dubins3d_shortest(q0, q1, 1.0, 0.3, model="helicopter")
    with pytest.raises(ValueError, match="max_horizontal_radius"):
        dubins3d_shortest(q0, q1, 1.0, 0.3, max_horizontal_radius=1.0)
    with pytest.raises(ValueError, match="pose"):
        dubins3d_shortest((0, 0, 0), q1, 1.0, 0.3)


def test_numerical_checks_on_known_curves():
    # helix of radius r and pitch angle g: horizontal curvature 1/r, 3D curvature cos(g)^2 / r
    r, g = 2.0, 0.25
    t = np.linspace(0.0, 3 * TWO_PI, 4001)
    P = np.column_stack([r * np.cos(t), r * np.sin(t), r * t * math.tan(g)])
    kh, pitch = max_curvature_and_pitch(P)
    assert kh == pytest.approx(1 / r, rel=1e-9)
    assert pitch == pytest.approx(g, rel=1e-5)
    assert max_curvature_3d(P) == pytest.approx(math.cos(g) ** 2 / r, rel=1e-5)
    assert max_curvature_and_pitch(P[:1]) == (0.0, 0.0)


# ------------------------------------------------------------------ shared helpers (one of each)
def test_segment_headings_fill_rules_on_vertical_segments():
    from ftastar.path.polyline import segment_headings

    # east, up, up, north, up, north-west ... then a vertical tail
    P = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 1], [1, 0, 2], [1, 1, 2], [1, 1, 3], [0, 2, 3], [0, 2, 5.0]])
    e, n, nw = 0.0, math.pi / 2, 3 * math.pi / 4
    assert segment_headings(P, fill="previous") == pytest.approx([e, e, e, n, n, nw, nw])
    assert segment_headings(P, fill="next") == pytest.approx([e, n, n, n, nw, nw, nw])
    assert segment_headings(P, fill="nearest") == pytest.approx([e, e, n, n, n, nw, nw])
    # leading vertical segments take the first heading; an all-vertical line heads 0
    assert segment_headings(P[1:], fill="previous")[:2] == pytest.approx([n, n])
    assert np.all(segment_headings([[0, 0, 0], [0, 0, 1], [0, 0, 3]]) == 0.0)
    with pytest.raises(ValueError):
        segment_headings(P, fill="last")


def test_headings_and_pitch_vertical_segment_keeps_the_previous_heading():
    """Before: a vertical segment got heading atan2(0, 0) = 0, a spurious 90-degree jump here."""
    from ftastar.path.polyline import headings_and_pitch

    P = np.array([[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 2, 1.0]])
    psi, theta = headings_and_pitch(P)
    assert psi == pytest.approx([math.pi / 2] * 4)
    assert theta == pytest.approx([0, math.pi / 2, 0, 0])


def test_one_angle_wrap_in_python_and_numba():
    from numba import njit

    from ftastar.vehicle.guidance import wrap_to_pi

    assert wrap_to_pi is wrap_angle
    a = np.linspace(-20, 20, 2001)
    ref = (a + math.pi) % (2 * math.pi) - math.pi
    assert np.array_equal(wrap_angle(a), ref)
    assert wrap_angle(math.pi) == -math.pi and wrap_angle(-math.pi) == -math.pi

    @njit
    def inside(x):
        return wrap_angle(x)

    assert np.array_equal(np.array([inside(float(x)) for x in a]), ref)


def test_smoothing_start_equal_to_goal_is_a_zero_length_path():
    """Improved FT-A* with start == goal used to raise IndexError in smoothing."""
    from ftastar.path.smooth import dubins_smooth

    p = np.array([5.0, 5.0, 5.0])
    sm = dubins_smooth(None, np.array([p, p]), np.array([p]), [0, 0], 10.0, 0.3)
    assert sm.ok and sm.samples.shape == (1, 5)
    assert np.array_equal(sm.samples[0, :3], p) and len(sm.waypoints) == 1


def test_plan_start_equal_to_goal_with_improved_ft_astar(tmp_path):
    from contract import run_cli

    y = tmp_path / "same.yaml"
    y.write_text("name: same\nworld: {size: [30, 30, 20], resolution: 1.0, obstacles: []}\n"
                 "start: [5, 5, 5]\ngoal: [5, 5, 5]\n")
    proc = run_cli(["plan", str(y), "--planner", "improved-ft-astar", "--json"])
    assert proc.returncode == 0, proc.stderr.decode()[-2000:]
    import json

    out = json.loads(proc.stdout)
    assert out["status"] == "found" and out["length_m"] == 0.0
