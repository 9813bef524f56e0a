"""The 3D Dubins path object: models, constants, the vertical (s, z) profile, sampling and measures."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..dubins import (
    TWO_PI,
    DubinsPath,
    advance_array,
    wrap_angle,
)

MODELS = ("vana_owen", "airplane")

# Horizontal radius is searched as R = rho * (1 + e) over log-spaced e.  Tiny e
# (R -> rho) gives a huge vertical radius, useful for very gentle climbs; the
# top end R = 1e4 rho makes Rv = rho to ~1e-8 relative.
E_MIN_LOG10, E_MAX_LOG10, E_PER_DECADE = -13.0, 4.0, 24
# Pre-turn angles tried per radius and direction before root finding, and the
# stride (in radius grid points) of the pre-turn scan.
PRE_TURN_SAMPLES = 48
PRE_TURN_STRIDE = 3
# Height differences below this (metres) are treated as level flight.
FLAT_DZ_M = 1e-12
# Relative slack when accepting a vertical climb angle at the pitch limit.
PITCH_SLACK = 1e-12


# --------------------------------------------------------------------------
# vertical (s, z) profile: up-arc, straight climb, down-arc, level at both ends


def vertical_profile(S: float, h: float, Rv: float, pm: float) -> tuple[float, float] | None:
    """Climb ``h >= 0`` over horizontal distance ``S`` with vertical radius ``Rv``.

    The only valid level-to-level profile is an up-arc of angle ``a``, a
    straight climb at pitch ``a`` and a down-arc of angle ``a`` (the (s, z)
    Dubins word LSR).  With ``l`` the straight length,
    ``l**2 = S**2 + h**2 - 4 h Rv`` and ``tan(a / 2) = h / (S + l)`` (a
    cancellation-free form of the tangent construction).

    Returns
    -------
    (a_rad, l_m) or None
        ``None`` when infeasible (circles overlap or ``a > pm``).
    """
    l2 = S * S + h * (h - 4.0 * Rv)
    if l2 < 0.0 or S <= 0.0:
        return None
    l = math.sqrt(l2)
    a = 2.0 * math.atan(h / (S + l))
    if a > pm * (1.0 + PITCH_SLACK):
        return None
    return min(a, pm), l


# --------------------------------------------------------------------------
# path object


@dataclass(frozen=True)
class Dubins3DPath:
    """A 3D Dubins path.

    The horizontal projection is a *prefix arc* (pre-turn and/or full helix
    loops) of radius ``horizontal_radius`` followed by the planar Dubins path
    ``horizontal``; the height profile along it is described by
    ``vertical_radius``, ``climb_angle`` and ``vertical_segment_lengths``.

    Attributes
    ----------
    start, end : tuple of float
        Poses ``(x_m, y_m, z_m, heading_rad)``; the vehicle is level at both
        ends for ``vana_owen``.
    rho : float
        Minimum turning radius of the vehicle, metres (bound on the 3D
        curvature for ``vana_owen``, on the horizontal one for ``airplane``).
    pitch_max : float
        Pitch (flight-path angle) limit, radians.
    case : str
        ``"low"``, ``"medium"`` or ``"high"`` altitude (Owen et al. 2014), see
        :func:`altitude_case`.
    length : float
        3D arc length, metres.
    horizontal : DubinsPath
        Planar Dubins path flown after the prefix arc, radius
        ``horizontal_radius``; its start heading is unwrapped (start heading
        plus ``prefix_turn``).
    horizontal_radius : float
        ``R >= rho`` of every horizontal arc, metres.
    vertical_radius : float
        ``Rv`` of the two pitch-changing arcs of the height profile, metres
        (``inf`` for level paths and for ``airplane``).
    prefix_turn : float
        Signed heading change of the prefix arc flown first, radians (+ left);
        ``n_loops`` full turns plus an optional pre-turn.
    climb_angle : float
        Pitch of the straight climb, radians, signed (+ climbing).
    vertical_segment_lengths : tuple of float
        3D arc lengths of the pitch-up arc, the straight climb and the
        pitch-down arc, metres (``(0, length, 0)`` for ``airplane`` / level).
    model : str
        One of :data:`MODELS`.
    """

    start: tuple[float, float, float, float]
    end: tuple[float, float, float, float]
    rho: float
    pitch_max: float
    case: str
    length: float
    horizontal: DubinsPath
    horizontal_radius: float
    vertical_radius: float
    prefix_turn: float
    climb_angle: float
    vertical_segment_lengths: tuple[float, float, float]
    model: str

    @property
    def n_loops(self) -> int:
        """Number of full helix turns in the prefix arc."""
        return int(abs(self.prefix_turn) // TWO_PI)

    @property
    def prefix_length(self) -> float:
        """Horizontal length of the prefix arc, metres."""
        return abs(self.prefix_turn) * self.horizontal_radius

    @property
    def horizontal_length(self) -> float:
        """Length of the horizontal projection (prefix arc + Dubins), metres."""
        return self.prefix_length + self.horizontal.length

    def _vertical_at(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(horizontal arc length, height gain, pitch) at 3D arc length ``sigma``."""
        sign = 1.0 if self.end[2] >= self.start[2] else -1.0
        g = abs(self.climb_angle)
        a1, ls, a2 = self.vertical_segment_lengths
        if not math.isfinite(self.vertical_radius):
            return sigma * math.cos(g), sign * sigma * math.sin(g), np.full_like(sigma, sign * g)
        Rv, S, h = self.vertical_radius, self.horizontal_length, abs(self.end[2] - self.start[2])
        up = sigma <= a1
        down = sigma > a1 + ls
        u_up = np.minimum(sigma, a1) / Rv
        u_st = np.clip(sigma - a1, 0.0, ls)
        u_dn = np.clip(self.length - sigma, 0.0, a2) / Rv
        s = np.where(
            up,
            Rv * np.sin(u_up),
            np.where(down, S - Rv * np.sin(u_dn), Rv * math.sin(g) + u_st * math.cos(g)),
        )
        # 2 Rv sin^2(x/2) == Rv (1 - cos x), without cancellation for huge Rv
        z = np.where(
            up,
            2.0 * Rv * np.sin(0.5 * u_up) ** 2,
            np.where(
                down,
                h - 2.0 * Rv * np.sin(0.5 * u_dn) ** 2,
                2.0 * Rv * math.sin(0.5 * g) ** 2 + u_st * math.sin(g),
            ),
        )
        pitch = np.where(up, u_up, np.where(down, u_dn, g))
        return s, sign * z, sign * pitch

    def _horizontal_at(self, s: np.ndarray) -> np.ndarray:
        out = self.horizontal.pose_at(s - self.prefix_length)
        if self.prefix_turn != 0.0:
            x0, y0, _, th0 = self.start
            kappa = math.copysign(1.0 / self.horizontal_radius, self.prefix_turn)
            pre = advance_array(x0, y0, th0, kappa, np.minimum(s, self.prefix_length))
            out = np.where((s < self.prefix_length)[:, None], pre, out)
        return out

    def pose_at(self, sigma_m) -> np.ndarray:
        """States at 3D arc length(s) ``sigma_m`` (clipped to [0, length]).

        Returns
        -------
        ndarray, shape (N, 5)
            ``x_m, y_m, z_m, heading_rad, pitch_rad`` (heading unwrapped,
            pitch positive when climbing).
        """
        sigma = np.clip(np.atleast_1d(np.asarray(sigma_m, dtype=np.float64)), 0.0, self.length)
        s, dz, pitch = self._vertical_at(sigma)
        hor = self._horizontal_at(np.clip(s, 0.0, self.horizontal_length))
        return np.column_stack([hor[:, 0], hor[:, 1], self.start[2] + dz, hor[:, 2], pitch])

    def sample(self, step_m: float, *, wrap_heading: bool = False) -> np.ndarray:
        """States every <= ``step_m`` metres of 3D arc length.

        Parameters
        ----------
        step_m : float
            Maximum spacing along the curve (hence also between positions), m.
        wrap_heading : bool
            Wrap headings to ``[-pi, pi)`` instead of keeping them continuous.

        Returns
        -------
        ndarray, shape (N, 5)
            Columns ``x_m, y_m, z_m, heading_rad, pitch_rad``.  Row 0 is the
            start, the last row the end (position exact, heading equal modulo
            2 pi).  Pitch is 0 at both ends for ``vana_owen`` and the constant
            climb angle for ``airplane``.  A zero-length path gives one row.
        """
        if not (step_m > 0.0):
            raise ValueError(f"step_m must be > 0 metres, got {step_m!r}")
        n = max(1, math.ceil(self.length / step_m)) if self.length > 0.0 else 0
        sigma = np.linspace(0.0, self.length, n + 1)
        out = self.pose_at(sigma)
        out[0, :4] = self.start
        if n:
            # spread propagation round-off linearly so the end is exact without a kink
            th_end = float(self.end[3])
            k = round((out[-1, 3] - th_end) / TWO_PI)
            target = np.array([*self.end[:3], th_end + k * TWO_PI])
            out[:, :4] += (sigma / sigma[-1])[:, None] * (target - out[-1, :4])
            out[-1, :4] = target
        if wrap_heading:
            out[:, 3] = wrap_angle(out[:, 3])
        return out
