"""Sensors against the truth: ray casting vs independent oracles, sonar geometry and errors, specs, altimeter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftastar.errors import InputError
from ftastar.sensing import (
    SONAR_PRESETS,
    Altimeter,
    AltimeterSpec,
    Sonar,
    altimeter_spec,
    attitude_matrix,
    body_directions,
    cast_rays,
    ray_voxels,
    sensor_spec,
)
from ftastar.world.grid import VoxelGrid
from ftastar.world.obstacles import Box, Sphere
from ftastar.world.store import build_block_occupancy, dense_from_blocks
from ftastar.world.validity import segment_voxels, voxel_blocked

SPHERE = Sphere((32.0, 24.0, 16.0), 7.3)
BOX = Box((6.0, 4.0, 0.0), (14.0, 44.0, 9.5))


@pytest.fixture(scope="module")
def truth():
    """A 48 x 48 x 32 m truth world at 1 m (inflation 0): a sphere and a box on the bottom."""
    grid = VoxelGrid.from_size((48.0, 48.0, 32.0), 1.0)
    occ = build_block_occupancy(grid, [SPHERE, BOX], 0.0)
    blocked = dense_from_blocks(occ, grid)[1:-1, 1:-1, 1:-1].astype(bool)
    return grid, occ, blocked


def _slab_entry(grid, blocked, o, d, max_range):
    """Oracle: least entry distance of the ray into any closed blocked voxel box (slab method), inf if none."""
    vox = np.argwhere(blocked)
    lo = grid.origin + vox * grid.resolution
    hi = lo + grid.resolution
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    t1 = np.where(d == 0, np.where((o >= lo) & (o <= hi), -np.inf, np.inf), t1)
    t2 = np.where(d == 0, np.where((o >= lo) & (o <= hi), np.inf, -np.inf), t2)
    near = np.minimum(t1, t2).max(axis=1)
    far = np.maximum(t1, t2).min(axis=1)
    ok = (near <= far) & (far >= 0) & (near <= max_range)
    return float(np.maximum(near[ok], 0.0).min()) if ok.any() else math.inf


def _random_rays(rng, n, grid):
    o = rng.uniform([1.0, 1.0, 1.0], np.asarray(grid.shape) - 1.0, (n, 3))
    d = rng.normal(size=(n, 3))
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


# ------------------------------------------------------------------ ray casting
def test_range_is_the_entry_distance_into_the_first_blocked_voxel(truth):
    grid, occ, blocked = truth
    o, d = _random_rays(np.random.default_rng(3), 150, grid)
    got = cast_rays(occ, o, d, 60.0)
    want = np.array([_slab_entry(grid, blocked, o[i], d[i], 60.0) for i in range(len(o))])
    assert np.isfinite(want).sum() > 20 and np.isinf(want).sum() > 20  # both cases exercised
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_range_to_a_sphere_is_within_a_voxel_diagonal_of_the_analytic_entry(truth):
    grid, occ, _ = truth
    rng = np.random.default_rng(5)
    c, R = np.asarray(SPHERE.center), SPHERE.radius
    # rays from 14 m away aimed at random points of the sphere's inner half
    o = c + 14.0 * np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] * 10)
    aim = c + rng.uniform(-0.5 * R, 0.5 * R, (len(o), 3))
    d = (aim - o) / np.linalg.norm(aim - o, axis=1, keepdims=True)
    got = cast_rays(occ, o, d, 30.0)
    b = np.einsum("ij,ij->i", o - c, d)
    analytic = -b - np.sqrt(b * b - (np.einsum("ij,ij->i", o - c, o - c) - R * R))
    assert np.all(np.abs(got - analytic) <= math.sqrt(3.0) * grid.resolution[0])


def test_walk_visits_the_segment_traversal_voxels_up_to_the_hit(truth):
    grid, occ, _ = truth
    o, d = _random_rays(np.random.default_rng(11), 60, grid)
    # rays through voxel corners and edges exercise the supercover ties
    o = np.vstack([o, [[20.0, 20.0, 20.0], [20.0, 24.0, 16.0], [3.0, 24.5, 12.0]]])
    d = np.vstack([d, np.array([[1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 1.0]]) /
                   np.linalg.norm([[1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 1.0]], axis=1, keepdims=True)])
    hits = 0
    for i in range(len(o)):
        vox, r = ray_voxels(occ, o[i], d[i], 40.0)
        ref = segment_voxels(occ, o[i], o[i] + 40.0 * d[i])
        np.testing.assert_array_equal(vox, ref[: len(vox)])
        inside = np.all((vox >= 0) & (vox < np.asarray(grid.shape)), axis=1)
        flags = [inside[n] and voxel_blocked(occ, *vox[n]) for n in range(len(vox))]
        if math.isfinite(r):
            hits += 1
            assert flags[-1] and not any(flags[:-1])
        else:
            assert not any(flags)
    assert hits > 10


def test_outside_the_grid_is_no_hit_and_a_ray_may_enter_from_outside(truth):
    _, occ, _ = truth
    # from 10 m outside the x = 0 face into the box (x from 6 m): entry at x = 6 m
    r = cast_rays(occ, [-10.0, 24.5, 5.5], [[1.0, 0.0, 0.0]], 100.0)
    assert r[0] == pytest.approx(16.0, abs=1e-9)
    # straight up out of the world and away from it: nothing
    assert np.isinf(cast_rays(occ, [40.0, 40.0, 30.0], [[0.0, 0.0, 1.0], [0.0, 0.6, 0.8]], 100.0)).all()
    # starting inside a blocked voxel: range 0; beyond max range: inf
    assert cast_rays(occ, [10.0, 20.0, 5.0], [[1.0, 0.0, 0.0]], 5.0)[0] == 0.0
    assert np.isinf(cast_rays(occ, [40.5, 24.5, 16.5], [[-1.0, 0.0, 0.0]], 0.5))[0]


# ------------------------------------------------------------------ sonar geometry
def test_beam_count_and_angular_extent_equal_the_fan():
    spec = sensor_spec({"h_fov_deg": 120.0, "v_fov_deg": 20.0, "h_beams": 64, "v_beams": 8, "tilt_deg": 0.0})
    d = body_directions(spec)
    assert d.shape == (64 * 8, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    az = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    el = np.degrees(np.arcsin(d[:, 2]))
    assert az.max() - az.min() == pytest.approx(120.0) and az.mean() == pytest.approx(0.0, abs=1e-9)
    assert el.max() - el.min() == pytest.approx(20.0) and el.mean() == pytest.approx(0.0, abs=1e-9)
    # the mount tilt (positive down) lowers the whole fan
    tilted = np.degrees(np.arcsin(body_directions(spec.model_copy(update={"tilt_deg": 15.0}))[:, 2]))
    assert tilted.max() == pytest.approx(-5.0) and tilted.min() == pytest.approx(-25.0)


def test_beams_turn_with_heading_and_pitch():
    sonar = Sonar(sensor_spec({"preset": "perfect", "h_beams": 3, "v_beams": 3}))
    centre = 4  # the middle beam of a 3 x 3 fan lies on the body's x axis
    np.testing.assert_allclose(sonar.directions(0.0, 0.0)[centre], [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(sonar.directions(math.pi / 2, 0.0)[centre], [0.0, 1.0, 0.0], atol=1e-12)
    psi, theta = math.radians(30.0), math.radians(20.0)  # nose up points the beam up
    np.testing.assert_allclose(sonar.directions(psi, theta)[centre],
                               [math.cos(theta) * math.cos(psi), math.cos(theta) * math.sin(psi), math.sin(theta)],
                               atol=1e-12)
    # the leftmost beam of the level row is 60 deg counter-clockwise of the heading
    left = sonar.directions(psi, 0.0)[5]
    assert math.degrees(math.atan2(left[1], left[0])) == pytest.approx(30.0 + 60.0)
    R = attitude_matrix(1.1, -0.4)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


def test_a_perfect_ping_measures_the_true_ranges(truth):
    _, occ, _ = truth
    sonar = Sonar("perfect")
    p = sonar.ping(occ, [24.5, 24.5, 12.5], 0.0, 0.0)
    want = cast_rays(occ, p.origin, p.directions, sonar.spec.range_m)
    np.testing.assert_array_equal(p.ranges, want)
    assert np.array_equal(p.hit, np.isfinite(want)) and p.hit.any() and not p.hit.all()
    assert p.max_range_m == 100.0 and sonar.period_s == pytest.approx(0.5)


# ------------------------------------------------------------------ sonar errors
@pytest.fixture(scope="module")
def wall():
    """A wall across x = 40..42 m: every beam of a narrow fan from x = 10 m hits it near 30 m."""
    grid = VoxelGrid.from_size((48.0, 64.0, 40.0), 1.0)
    return build_block_occupancy(grid, [Box((40.0, 0.0, 0.0), (42.0, 64.0, 40.0))], 0.0)


def test_range_noise_and_dropout_statistics(wall):
    spec = sensor_spec({"preset": "perfect", "h_fov_deg": 40.0, "v_fov_deg": 20.0, "h_beams": 128, "v_beams": 16,
                        "range_noise_m": 0.5, "dropout": 0.1})
    sonar = Sonar(spec, seed=7)
    err, drops, n = [], 0, 0
    for _ in range(5):
        p = sonar.ping(wall, [10.2, 32.3, 20.1], 0.0, 0.0)
        true = cast_rays(wall, p.origin, p.directions, spec.range_m)
        assert np.isfinite(true).all()
        drops += int(np.isnan(p.ranges).sum())
        n += len(true)
        err.append((p.ranges - true)[p.hit])
    e = np.concatenate(err)
    assert abs(e.mean()) < 4 * 0.5 / math.sqrt(len(e))
    assert e.std() == pytest.approx(0.5, rel=0.05)
    assert abs(drops / n - 0.1) < 4 * math.sqrt(0.1 * 0.9 / n)


def test_the_same_seed_gives_the_same_pings(wall):
    spec = SONAR_PRESETS["fls-default"]
    a, b, c = Sonar(spec, seed=3), Sonar(spec, seed=3), Sonar(spec, seed=4)
    for _ in range(3):
        pa = a.ping(wall, [10.0, 30.0, 20.0], 0.1, 0.05)
        pb = b.ping(wall, [10.0, 30.0, 20.0], 0.1, 0.05)
        pc = c.ping(wall, [10.0, 30.0, 20.0], 0.1, 0.05)
        np.testing.assert_array_equal(pa.ranges, pb.ranges)
        assert not np.array_equal(pa.ranges, pc.ranges, equal_nan=True)


def test_echoes_inside_the_blanking_distance_carry_no_information(wall):
    p = Sonar(sensor_spec({"preset": "perfect", "min_range_m": 3.0}), seed=0).ping(wall, [38.5, 32.0, 20.0], 0.0)
    centre = np.argmax(p.directions[:, 0])
    assert np.isnan(p.ranges[centre]) and not p.hit[centre]  # the wall is 1.5 m ahead


# ------------------------------------------------------------------ specs
def test_presets_and_overrides():
    assert sensor_spec(None) == SONAR_PRESETS["fls-default"] == sensor_spec("fls-default")
    d = SONAR_PRESETS["fls-default"]
    assert (d.h_fov_deg, d.v_fov_deg, d.range_m, d.ping_rate_hz) == (120.0, 20.0, 100.0, 2.0)
    assert SONAR_PRESETS["perfect"].range_noise_m == 0 and SONAR_PRESETS["perfect"].dropout == 0
    s = sensor_spec({"preset": "fls-imaging", "range_m": 30})
    assert s.range_m == 30.0 and s.h_fov_deg == SONAR_PRESETS["fls-imaging"].h_fov_deg
    assert {"fls-default", "fls-imaging", "fls-long-range", "perfect"} <= set(SONAR_PRESETS)


@pytest.mark.parametrize("value, field", [
    ({"range_m": 0}, "sensor.range_m"),
    ({"range_m": float("nan")}, "sensor.range_m"),
    ({"h_fov_deg": 0}, "sensor.h_fov_deg"),
    ({"h_fov_deg": 400}, "sensor.h_fov_deg"),
    ({"v_fov_deg": 0.0}, "sensor.v_fov_deg"),
    ({"h_beams": 0}, "sensor.h_beams"),
    ({"v_beams": 0}, "sensor.v_beams"),
    ({"h_beams": 2.5}, "sensor.h_beams"),
    ({"h_beams": 64.0}, "sensor.h_beams"),
    ({"range_m": "100"}, "sensor.range_m"),
    ({"dropout": True}, "sensor.dropout"),
    ({"dropout": 1.5}, "sensor.dropout"),
    ({"dropout": -0.1}, "sensor.dropout"),
    ({"range_noise_m": -1}, "sensor.range_noise_m"),
    ({"ping_rate_hz": 0}, "sensor.ping_rate_hz"),
    ({"min_range_m": 100.0}, "sensor.min_range_m"),
    ({"tilt_deg": 120}, "sensor.tilt_deg"),
    ({"h_beams": 1000, "v_beams": 1000}, "sensor.h_beams"),
    ({"beam_width_deg": 1}, "sensor.beam_width_deg"),
    ({"preset": "sidescan"}, "sensor.preset"),
    ("sidescan", "sensor"),
    (42, "sensor"),
])
def test_bad_sensor_specs_name_the_field(value, field):
    with pytest.raises(InputError) as ei:
        sensor_spec(value)
    assert ei.value.field == field
    assert "\n" not in str(ei.value) and ei.value.problem


def test_messages_say_what_is_allowed():
    with pytest.raises(InputError, match=r"sensor\.range_m: must be > 0 m"):
        sensor_spec({"range_m": 0})
    with pytest.raises(InputError, match=r"between 0 and 1"):
        sensor_spec({"dropout": 2})
    with pytest.raises(InputError, match=r"altimeter\.range_m"):
        altimeter_spec({"range_m": -3})


# ------------------------------------------------------------------ altimeter
def test_altimeter_measures_the_range_to_the_voxelised_bottom(truth):
    _, occ, _ = truth
    alt = Altimeter(AltimeterSpec(range_noise_m=0.0))
    # the box's top voxels end at z = 10 m (centres at z <= 9.5 m are blocked)
    assert alt.measure(occ, [10.3, 20.7, 25.0]) == pytest.approx(15.0, abs=1e-9)
    assert math.isnan(alt.measure(occ, [40.5, 40.5, 25.0]))  # nothing below
    assert math.isnan(Altimeter(AltimeterSpec(range_m=5.0, range_noise_m=0.0)).measure(occ, [10.3, 20.7, 25.0]))
    p = alt.ping(occ, [10.3, 20.7, 25.0])
    assert p.hit.tolist() == [True] and p.directions.tolist() == [[0.0, 0.0, -1.0]]
