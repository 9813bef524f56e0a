"""The back-off manoeuvre (astern on the held heading and depth) of the closed loop's boxed-in escape."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftastar.errors import InputError
from ftastar.vehicle.guidance import ControllerGains
from ftastar.vehicle.manoeuvres import back_off
from ftastar.vehicle.registry import make_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return make_vehicle("px210")


@pytest.mark.parametrize("u0", [0.0, 0.8, 1.5433])
def test_backs_off_on_its_heading_and_stops(vehicle, u0):
    psi = 0.7
    x0 = np.array([10.0, -4.0, 12.0, psi, u0, 0.0, 0.0, 0.0])
    t, S = back_off(vehicle, ControllerGains.for_vehicle(vehicle), x0, 8.0, speed_m_s=0.3)
    fwd = np.array([math.cos(psi), math.sin(psi)])
    along = (S[:, :2] - x0[:2]) @ fwd
    cross = (S[:, :2] - x0[:2]) @ np.array([-fwd[1], fwd[0]])
    assert along[-1] <= -8.0  # at least the asked distance behind the start
    assert np.abs(cross).max() < 0.05  # straight back on the heading line
    assert np.abs(S[:, 3] - psi).max() < 1e-3 and np.abs(S[:, 2] - 12.0).max() < 1e-6  # heading, depth held
    assert abs(S[-1, 4]) < 5e-3  # at rest at the end
    assert S[:, 4].min() > -0.3 * 1.2  # never faster astern than asked (plus the loop's overshoot)
    # a vehicle making way first runs on: it stops within its stopping distance, which grows with speed
    assert along.max() >= 0.0 and (u0 == 0.0 or along.max() > 0.1)
    assert t[-1] == pytest.approx((len(t) - 1) * 0.05)


def test_stopping_run_grows_with_speed(vehicle):
    g = ControllerGains.for_vehicle(vehicle)
    runs = []
    for u0 in (0.5, 1.0, 1.5):
        _, S = back_off(vehicle, g, np.array([0, 0, 5.0, 0, u0, 0, 0, 0]), 5.0)
        runs.append(S[:, 0].max())
    assert runs[0] < runs[1] < runs[2]


@pytest.mark.parametrize("kw, field", [({"distance_m": 0.0}, "distance_m"), ({"distance_m": float("nan")}, "distance_m"),
                                       ({"distance_m": 5.0, "speed_m_s": 0.0}, "speed_m_s"),
                                       ({"distance_m": 5.0, "speed_m_s": 50.0}, "speed_m_s")])
def test_bad_input(vehicle, kw, field):
    with pytest.raises(InputError) as e:
        back_off(vehicle, ControllerGains.for_vehicle(vehicle), np.zeros(8), **kw)
    assert e.value.field == field
