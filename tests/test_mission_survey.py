"""The survey lawnmower: line count and spacing, coverage (shapely swaths), the automatic line heading, skip order."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely import affinity

from ftastar.mission.survey import (
    bearing_of_angle_deg,
    coverage_fraction,
    lawnmower_lines,
    line_order,
    min_width_direction,
    turn_samples,
)


def _rect(w, h, angle_deg=0.0):
    return affinity.rotate(shapely.box(0, 0, w, h), angle_deg, origin=(0, 0))


@pytest.mark.parametrize("spacing", [7.0, 10.0, 13.0])
def test_lines_are_spaced_parallel_and_cover_a_rectangle(spacing):
    poly = _rect(100, 40)
    lines = lawnmower_lines(poly, spacing, 0.0)
    assert len(lines) == math.ceil(40 / spacing)
    ys = np.array([ln.start[1] for ln in lines])
    np.testing.assert_allclose(np.diff(ys), spacing)
    assert ys[0] - 0 <= spacing / 2 + 1e-9 and 40 - ys[-1] <= spacing / 2 + 1e-9  # outer lines within half a swath
    for ln in lines:
        (a, b), = ln.pieces
        assert a[1] == pytest.approx(b[1]) and b[0] > a[0]  # along +x, the whole width
        assert ln.length_m == pytest.approx(100.0)
    assert coverage_fraction(poly, lines, spacing) == pytest.approx(1.0)


def test_coverage_of_a_concave_polygon_and_its_split_lines():
    poly = shapely.Polygon([(0, 0), (60, 0), (60, 50), (40, 50), (40, 15), (20, 15), (20, 50), (0, 50)])  # a U
    lines = lawnmower_lines(poly, 5.0, 0.0)
    assert max(len(ln.pieces) for ln in lines) == 2  # the U's arms cut the upper lines in two
    assert coverage_fraction(poly, lines, 5.0) > 0.99
    for ln in lines:
        for p in ln.pieces:
            assert poly.buffer(1e-6).contains(shapely.LineString(p))


def test_auto_heading_is_the_minimum_width_direction_of_a_rotated_rectangle():
    poly = _rect(120, 30, 30.0)  # long side at 30 deg from +x: compass bearing 60 deg
    theta, width = min_width_direction(poly)
    assert math.degrees(theta) == pytest.approx(30.0, abs=1e-6)
    assert width == pytest.approx(30.0)
    assert bearing_of_angle_deg(theta) == pytest.approx(60.0)
    auto = len(lawnmower_lines(poly, 5.0, theta))
    across = len(lawnmower_lines(poly, 5.0, theta + math.pi / 2))
    assert auto == 6 and across == 24
    # no other direction needs fewer lines
    assert all(len(lawnmower_lines(poly, 5.0, math.radians(a))) >= auto for a in range(0, 180, 5))


def test_skip_order_keeps_consecutive_lines_two_radii_apart():
    order = line_order(12, 5.0, 8.0, "skip")  # 2 rho = 16 m: at least 4 lines apart
    assert sorted(order) == list(range(12))
    gaps = np.abs(np.diff(order))
    assert (gaps >= 4).mean() > 0.8
    assert line_order(12, 5.0, 8.0, "dubins") == list(range(12))
    assert line_order(12, 20.0, 8.0, "skip") == list(range(12))  # wide spacing: no need to skip


def test_turn_is_tangent_at_both_ends_and_within_the_radius():
    T = turn_samples(np.array([0.0, 0.0, -5.0]), 0.0, np.array([0.0, 6.0, -5.0]), math.pi, 8.0)
    d0 = T[1] - T[0]
    d1 = T[-1] - T[-2]
    assert abs(math.atan2(d0[1], d0[0])) < math.radians(2)
    assert abs(abs(math.atan2(d1[1], d1[0])) - math.pi) < math.radians(2)
    np.testing.assert_allclose(T[-1], [0.0, 6.0, -5.0], atol=1e-9)
    # Menger curvature of consecutive samples stays within 1 / rho
    a, b, c = T[:-2, :2], T[1:-1, :2], T[2:, :2]
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    k = 2 * cross / (np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - b, axis=1) * np.linalg.norm(c - a, axis=1))
    assert k.max() <= 1 / 8.0 * 1.01
