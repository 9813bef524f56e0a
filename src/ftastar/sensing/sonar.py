"""The simulated forward-looking sonar: beam geometry in the body frame, attitude, one ping against the truth.

Frames (the world's: x east, y north, z up).  The body frame is x forward, y left,
z up; the vehicle's heading ``psi`` is its yaw from +x counter-clockwise and its
pitch ``theta`` is positive nose-up, so the body x axis points along
``(cos theta cos psi, cos theta sin psi, sin theta)``.  A beam at azimuth ``a``
(positive to the left) and elevation ``e`` (positive up) of the fan, with the
mount pitched down by ``tilt``, points along
``R_z(psi) R_y(-theta) (cos(e - tilt) cos a, cos(e - tilt) sin a, sin(e - tilt))``
(``R_y(-theta)`` raises the nose for ``theta > 0``).

What a ping returns per beam (:class:`Ping`): the measured range (metres, Gaussian
error, clipped to ``[0, range_m]``) where an echo came back; ``inf`` where nothing
was within range (the beam saw open water: free to ``max_range_m``); ``nan`` where
the beam dropped out or the echo was inside the blanking distance (no information).
A real sonar cannot tell a dropout from open water; the simulation keeps them apart
so the map can be conservative (:class:`~ftastar.sensing.logodds.LogOddsMap` never
clears anything with a dropped beam).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..world.validity import Occupancy
from .raycast import cast_rays
from .spec import SonarSpec, sensor_spec


class Ping(NamedTuple):
    """One sonar ping (or altimeter measurement) in the world frame.

    Attributes
    ----------
    origin : ndarray, float64, (3,)
        The sensor's position, metres.
    directions : ndarray, float64, (N, 3)
        Unit beam directions in the world frame.
    ranges : ndarray, float64, (N,)
        Measured range per beam, metres; ``inf``: nothing within ``max_range_m``;
        ``nan``: no information (dropout or blanked).
    hit : ndarray, bool, (N,)
        True where an echo came back (``ranges`` finite).
    max_range_m : float
        The sensor's maximum range, metres.
    """

    origin: np.ndarray
    directions: np.ndarray
    ranges: np.ndarray
    hit: np.ndarray
    max_range_m: float


def _fan(fov_deg: float, n: int) -> np.ndarray:
    """``n`` angles (radians) spread evenly edge to edge over ``fov_deg``; one beam sits on the axis."""
    if n == 1:
        return np.zeros(1)
    half = 0.5 * np.radians(fov_deg)
    return np.linspace(-half, half, n)


def body_directions(spec: SonarSpec) -> np.ndarray:
    """The unit beam directions in the body frame (x forward, y left, z up), mount tilt included.

    Parameters
    ----------
    spec : SonarSpec

    Returns
    -------
    ndarray, float64, (h_beams * v_beams, 3)
        Row ``iv * h_beams + ih``: elevation row ``iv`` (bottom to top), azimuth ``ih``
        (right to left).
    """
    az = _fan(spec.h_fov_deg, spec.h_beams)
    el = _fan(spec.v_fov_deg, spec.v_beams) - np.radians(spec.tilt_deg)
    E, A = np.meshgrid(el, az, indexing="ij")
    d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1)
    return d.reshape(-1, 3)


def attitude_matrix(heading_rad: float, pitch_rad: float) -> np.ndarray:
    """Body-to-world rotation of a vehicle at ``heading_rad`` (yaw from +x, CCW) and ``pitch_rad`` (nose up).

    Parameters
    ----------
    heading_rad, pitch_rad : float

    Returns
    -------
    ndarray, (3, 3)
        ``R_z(heading) @ R_y(-pitch)``; ``R @ (1, 0, 0)`` is the body's x axis in the world.
    """
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cy, sy = np.cos(heading_rad), np.sin(heading_rad)
    ry = np.array([[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry


class Sonar:
    """A forward-looking sonar on the simulated vehicle, looking at the truth.

    Parameters
    ----------
    spec : SonarSpec, str or mapping
        The sonar (anything :func:`~ftastar.sensing.spec.sensor_spec` accepts).
    seed : int
        Seed of the one ``numpy.random.Generator`` behind noise and dropouts: the same
        seed and the same sequence of pings give the same results.
    """

    def __init__(self, spec: SonarSpec | str | dict | None = None, seed: int = 0):
        self.spec = sensor_spec(spec)
        self.rng = np.random.default_rng(seed)
        self._body = body_directions(self.spec)

    @property
    def period_s(self) -> float:
        """Seconds between pings (``1 / ping_rate_hz``)."""
        return 1.0 / self.spec.ping_rate_hz

    def directions(self, heading_rad: float, pitch_rad: float = 0.0) -> np.ndarray:
        """The beam directions (N, 3) in the world frame at the given attitude (radians)."""
        return np.ascontiguousarray(self._body @ attitude_matrix(heading_rad, pitch_rad).T)

    def ping(self, truth_occ: Occupancy, position, heading_rad: float, pitch_rad: float = 0.0) -> Ping:
        """One ping from ``position`` (metres) at the vehicle's attitude (radians) against ``truth_occ``.

        Parameters
        ----------
        truth_occ : Occupancy
            The truth world's raw occupancy (``truth.occupancy``, inflation 0).
        position : array_like, (3,)
            The sonar's position, metres (world frame).
        heading_rad, pitch_rad : float
            Vehicle yaw from +x counter-clockwise and pitch positive nose-up.

        Returns
        -------
        Ping
        """
        origin = np.asarray(position, dtype=np.float64).reshape(3).copy()
        dirs = self.directions(heading_rad, pitch_rad)
        true = cast_rays(truth_occ, origin, dirs, self.spec.range_m)
        return apply_errors(true, origin, dirs, self.spec.range_m, self.spec.min_range_m,
                            self.spec.range_noise_m, self.spec.range_noise_frac, self.spec.dropout, self.rng)


def apply_errors(true: np.ndarray, origin: np.ndarray, dirs: np.ndarray, range_m: float, min_range_m: float,
                 noise_m: float, noise_frac: float, dropout: float, rng: np.random.Generator) -> Ping:
    """The :class:`Ping` of true ranges with noise, dropouts and blanking applied.

    Parameters
    ----------
    true : ndarray, (N,)
        True ranges (:func:`~ftastar.sensing.raycast.cast_rays`), metres, ``inf`` = no hit.
    origin, dirs : ndarray
        The sensor's position (3,) and beam directions (N, 3).
    range_m, min_range_m : float
        Maximum range and blanking distance, metres.
    noise_m, noise_frac : float
        Range error standard deviation: ``noise_m + noise_frac * range``.
    dropout : float
        Probability a beam returns nothing.
    rng : numpy.random.Generator
        Draws ``N`` uniforms then ``N`` normals every call (determinism).
    """
    n = len(true)
    dropped = rng.random(n) < dropout
    z = rng.standard_normal(n)
    echo = np.isfinite(true)
    sigma = noise_m + noise_frac * np.where(echo, true, 0.0)
    ranges = np.where(echo, np.clip(true + sigma * z, 0.0, range_m), np.inf)
    ranges[dropped | (echo & (true < min_range_m))] = np.nan
    return Ping(origin, dirs, ranges, np.isfinite(ranges), float(range_m))
