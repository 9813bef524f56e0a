"""The independent flyability check (path/verify.py) against closed forms: circles, helices, lines, zigzags."""

import math

import numpy as np
import pytest

from ftastar.errors import InputError
from ftastar.path.verify import check_flyable
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.world import build_world

RADIUS, MARGIN = 0.5, 1.0
CENTRE, R_SPHERE = np.array([30.0, 30.0, 30.0]), 5.0
# conservative inflation at 1 m voxels: a voxel is blocked when its centre is within
# R_SPHERE + RADIUS + MARGIN + sqrt(3)/2 of the centre; a point is up to sqrt(3)/2 from its voxel's centre
BLOCKED_WITHIN = R_SPHERE + RADIUS + MARGIN + math.sqrt(3) / 2
SURE_FREE = BLOCKED_WITHIN + math.sqrt(3) / 2  # every point farther than this from the centre is free
SURE_BLOCKED = BLOCKED_WITHIN - math.sqrt(3) / 2  # every point nearer than this is blocked


@pytest.fixture(scope="module")
def empty():
    sc = scenario_from_dict({"name": "empty", "world": {"size": [60, 60, 60], "resolution": 1.0, "obstacles": []},
                             "start": [1, 1, 1], "goal": [2, 2, 2]})
    return build_world(sc.world, vehicle_radius_m=RADIUS, safety_margin_m=MARGIN)


@pytest.fixture(scope="module")
def sphere():
    sc = scenario_from_dict({"name": "sphere", "world": {"size": [60, 60, 60], "resolution": 1.0, "obstacles": [
        {"type": "sphere", "center": CENTRE.tolist(), "radius": R_SPHERE}]}, "start": [1, 1, 1], "goal": [2, 2, 2]})
    return build_world(sc.world, vehicle_radius_m=RADIUS, safety_margin_m=MARGIN)


def helix(r, c, ds=0.5, turns=1.5, centre=(30.0, 30.0, 10.0)):
    """Points (r cos t, r sin t, c t) every ds of arc length: curvature r/(r^2+c^2), pitch atan(c/r)."""
    speed = math.hypot(r, c)
    t = np.arange(0.0, turns * 2 * math.pi, ds / speed)
    return np.c_[centre[0] + r * np.cos(t), centre[1] + r * np.sin(t), centre[2] + c * t]


@pytest.mark.parametrize("r,c", [(10.0, 0.0), (8.0, 2.0), (5.0, 2.0), (12.0, 4.0)])
def test_helix_curvature_and_pitch_match_closed_form(empty, r, c):
    P = helix(r, c)
    kappa, pitch = r / (r * r + c * c), math.atan2(c, r)
    rho = 1.0 / kappa
    res = check_flyable(empty, P, rho, max(pitch, 0.1))
    assert res.ok, res.message
    assert res.message == ""
    assert res.collision_free and res.first_collision_m is None
    assert res.max_curvature_1_m == pytest.approx(kappa, rel=1e-3)
    assert res.max_pitch_rad == pytest.approx(pitch, rel=1e-3, abs=1e-12)
    # a vehicle whose turns are 5 % wider cannot fly it; one whose climb limit is 5 % lower neither (c > 0)
    tight = check_flyable(empty, P, 1.05 * rho, max(pitch, 0.1))
    assert not tight.ok and not tight.curvature_ok and tight.pitch_ok
    assert "curvature" in tight.message
    if c > 0:
        steep = check_flyable(empty, P, rho, pitch / 1.05)
        assert not steep.ok and steep.curvature_ok and not steep.pitch_ok
        assert "pitch" in steep.message


def test_tolerance_is_relative(empty):
    P = helix(10.0, 0.0)
    assert check_flyable(empty, P, 10.15, 0.5, tol=0.02).curvature_ok  # 1/10 <= 1.02/10.15
    assert not check_flyable(empty, P, 10.15, 0.5, tol=0.01).curvature_ok  # 1/10 > 1.01/10.15


def test_near_duplicate_samples_do_not_fake_curvature(empty):
    P = helix(10.0, 1.0)
    P = np.insert(P, 20, P[20] + 1e-9, axis=0)  # a near-duplicate sample, as piece joints produce
    P = np.vstack([P, P[-1]])  # an exact duplicate at the end
    res = check_flyable(empty, P, 10.1, 0.2)
    assert res.ok, res.message
    assert res.max_curvature_1_m == pytest.approx(10.0 / 101.0, rel=1e-3)


def test_line_through_obstacle_reports_first_collision(sphere):
    P = np.array([[5.0, 30.0, 30.0], [55.0, 30.0, 30.0]])
    res = check_flyable(sphere, P, 10.0, 0.5)
    assert not res.ok and not res.collision_free
    assert res.curvature_ok and res.pitch_ok
    x, y, z = res.first_collision_m
    # the first blocked point is where the line enters the inflated sphere, within a voxel
    assert 30.0 - SURE_FREE <= x <= 30.0 - SURE_BLOCKED
    assert (y, z) == (30.0, 30.0)
    assert "collision at (" in res.message and f"{x:g}" in res.message
    assert "\n" not in res.message


def test_grazing_path_outside_inflation_is_free(sphere):
    # a curved pass (an arc about the sphere's centre) just outside the inflated sphere ...
    t = np.linspace(-1.0, 1.0, 200)
    near = SURE_FREE + 0.1
    P = np.c_[30.0 + near * np.cos(t), 30.0 + near * np.sin(t), np.full_like(t, 30.0)]
    res = check_flyable(sphere, P, 5.0, 0.5)
    assert res.ok, res.message
    # ... and the same pass just inside collides (the test can fail)
    inner = SURE_BLOCKED - 0.1
    Q = np.c_[30.0 + inner * np.cos(t), 30.0 + inner * np.sin(t), np.full_like(t, 30.0)]
    assert not check_flyable(sphere, Q, 5.0, 0.5).collision_free
    # a straight line tangent to the sure-free sphere, and one cutting into the sure-blocked one
    assert check_flyable(sphere, [[30.0 + near, 5.0, 30.0], [30.0 + near, 55.0, 30.0]], 5.0, 0.5).ok
    assert not check_flyable(sphere, [[30.0 + inner, 5.0, 30.0], [30.0 + inner, 55.0, 30.0]], 5.0, 0.5).ok


def test_sparse_waypoints_are_resampled_for_collision(sphere):
    # two samples on either side: only the re-sampling between them finds the sphere
    P = np.array([[30.0, 10.0, 30.0], [30.0, 50.0, 30.0]])
    assert bool(sphere.is_free(P).all())
    res = check_flyable(sphere, P, 10.0, 0.5)
    assert not res.collision_free
    assert res.first_collision_m[1] < 30.0


def test_zigzag_fails_curvature(empty):
    x = np.arange(0.0, 20.0, 0.5) + 10.0
    y = 20.0 + 0.3 * (np.arange(len(x)) % 2)
    P = np.c_[x, y, np.full_like(x, 20.0)]
    res = check_flyable(empty, P, 5.0, 0.5)
    assert res.collision_free and res.pitch_ok
    assert not res.curvature_ok and not res.ok
    assert res.max_curvature_1_m > 1.0  # a 0.3 m zigzag at 0.5 m spacing: ~2 sin(62 deg) / 1 m
    assert res.message.startswith("curvature")


def test_steep_line_fails_pitch(empty):
    P = np.array([[10.0, 10.0, 10.0], [20.0, 10.0, 20.0]])  # 45 deg
    res = check_flyable(empty, P, 5.0, math.radians(30))
    assert res.collision_free and res.curvature_ok
    assert not res.pitch_ok
    assert res.max_pitch_rad == pytest.approx(math.pi / 4)
    assert "pitch 45.00 deg > limit 30.00 deg" in res.message
    assert check_flyable(empty, P, 5.0, math.radians(46)).ok


def test_outside_world_is_a_collision(empty):
    P = np.array([[50.0, 30.0, 30.0], [70.0, 30.0, 30.0]])
    res = check_flyable(empty, P, 5.0, 0.5)
    assert not res.collision_free
    assert 59.9 <= res.first_collision_m[0] <= 60.1


def test_single_point(empty, sphere):
    assert check_flyable(empty, [[10.0, 10.0, 10.0]], 5.0, 0.5).ok
    res = check_flyable(sphere, [CENTRE], 5.0, 0.5)
    assert not res.ok and res.first_collision_m == tuple(CENTRE)


@pytest.mark.parametrize("kw,field", [
    (dict(samples_m=np.zeros((0, 3))), "samples_m"),
    (dict(samples_m=np.zeros((4, 2))), "samples_m"),
    (dict(samples_m=np.array([[1.0, 1.0, np.nan]])), "samples_m"),
    (dict(turning_radius_m=0.0), "turning_radius_m"),
    (dict(max_pitch_rad=0.0), "max_pitch_rad"),
    (dict(max_pitch_rad=2.0), "max_pitch_rad"),
    (dict(step_m=0.0), "step_m"),
    (dict(tol=-0.1), "tol"),
])
def test_bad_input(empty, kw, field):
    args = dict(samples_m=np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]), turning_radius_m=5.0, max_pitch_rad=0.5)
    args.update(kw)
    step = args.pop("step_m", 0.1)
    tol = args.pop("tol", 0.02)
    with pytest.raises(InputError) as err:
        check_flyable(empty, args["samples_m"], args["turning_radius_m"], args["max_pitch_rad"], step_m=step, tol=tol)
    assert err.value.field == field
