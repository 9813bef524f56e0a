"""The data every exporter writes: :class:`ExportTrack`, built from a plan or a flight.

An :class:`ExportTrack` is a sampled path in a world's local ENU frame
(docs/frames.md) with, per sample, the time, speed, heading (radians from +x,
counter-clockwise), pitch (radians, + climbing), the leg it belongs to and
whether it is a waypoint; plus the world's :class:`~ftastar.world.frames.LocalFrame`
(``None`` without a geographic reference).  The exporters derive everything
geographic (lat/lon, depth, compass bearings) from it, so every format says the
same thing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..world.frames import NO_FRAME_HINT, LocalFrame, frame_of


@dataclass
class ExportTrack:
    """A sampled path to export (one or several legs).

    Attributes
    ----------
    xyz : (N, 3) float
        Local ENU positions, metres.
    t_s : (N,) float
        Time of each sample after departure, s.
    speed_m_s : (N,) float
        Speed at each sample (over ground for a flight), m/s.
    heading_rad : (N,) float
        Heading, radians from +x counter-clockwise.
    pitch_rad : (N,) float
        Pitch (flight-path angle), radians, + climbing.
    leg : (N,) int
        Index into ``leg_names`` of each sample's leg (non-decreasing).
    waypoint : (N,) bool
        True on the samples that are waypoints (the planner's nodes).
    leg_names : list of str
        One name per leg.
    name : str
        What the track is (``"paper-6 improved-ft-astar plan"``).
    frame : LocalFrame or None
        The world's geographic frame (``None``: local metres only).
    kind : str
        ``"plan"`` or ``"flight"``.
    """

    xyz: np.ndarray
    t_s: np.ndarray
    speed_m_s: np.ndarray
    heading_rad: np.ndarray
    pitch_rad: np.ndarray
    leg: np.ndarray
    waypoint: np.ndarray
    leg_names: list[str]
    name: str
    frame: LocalFrame | None = None
    kind: str = "plan"
    _ll: tuple | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.xyz = np.asarray(self.xyz, dtype=np.float64).reshape(-1, 3)
        n = len(self.xyz)
        self.t_s = np.asarray(self.t_s, dtype=np.float64).reshape(n)
        self.speed_m_s = np.asarray(self.speed_m_s, dtype=np.float64).reshape(n)
        self.heading_rad = np.asarray(self.heading_rad, dtype=np.float64).reshape(n)
        self.pitch_rad = np.asarray(self.pitch_rad, dtype=np.float64).reshape(n)
        self.leg = np.asarray(self.leg, dtype=np.int64).reshape(n)
        self.waypoint = np.asarray(self.waypoint, dtype=bool).reshape(n)
        self.leg_names = [str(s) for s in self.leg_names]
        if n and (self.leg.min() < 0 or self.leg.max() >= len(self.leg_names)):
            raise ValueError(f"leg indices must be in [0, {len(self.leg_names)}) (the leg_names)")
        if n and np.any(np.diff(self.leg) < 0):
            raise ValueError("leg indices must be non-decreasing along the track")

    def __len__(self) -> int:
        return len(self.xyz)

    # ------------------------------------------------------------ derived
    def latlon(self, fmt: str = "this format") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lat, lon, depth)`` of every sample (degrees, degrees, metres positive down).

        Raises
        ------
        InputError
            Naming ``--export`` when the track has no geographic frame.
        """
        if self.frame is None:
            raise InputError("--export", f"{fmt} needs latitude and longitude, but {NO_FRAME_HINT}")
        if self._ll is None:
            self._ll = self.frame.to_latlon(self.xyz) if len(self) else (np.zeros(0), np.zeros(0), np.zeros(0))
        return self._ll

    def bearing_deg(self) -> np.ndarray:
        """Compass bearing of the heading at every sample, degrees clockwise from north in [0, 360).

        From true north with a frame (the meridian convergence at each sample added),
        from the frame's +y (grid north) without one.
        """
        if self.frame is None:
            return np.mod(90.0 - np.degrees(self.heading_rad), 360.0)
        return self.frame.compass_bearing_deg(self.heading_rad, self.xyz[:, :2] if len(self) else None)

    def simplified(self, tolerance_m: float) -> ExportTrack:
        """This track with only the samples that keep it within ``tolerance_m`` (metres) of itself.

        A 3-D Douglas-Peucker simplification (:func:`ftastar.export.simplify.simplify_indices`):
        every dropped sample lies within ``tolerance_m`` of the kept polyline, which an autopilot
        flies straight from item to item. The waypoints, each leg's first and last samples and
        the samples on either side of a speed change are kept; time, speed, heading and pitch are
        those of the kept samples.
        """
        from .simplify import simplify_indices

        n = len(self)
        keep = self.waypoint.copy()
        if n:
            edge = np.flatnonzero(np.diff(self.leg) != 0)
            keep[edge] = keep[np.minimum(edge + 1, n - 1)] = True
            change = np.flatnonzero(np.diff(self.speed_m_s) != 0)
            keep[change] = keep[np.minimum(change + 1, n - 1)] = True
        idx = simplify_indices(self.xyz, float(tolerance_m), keep)
        return ExportTrack(self.xyz[idx], self.t_s[idx], self.speed_m_s[idx], self.heading_rad[idx],
                           self.pitch_rad[idx], self.leg[idx], self.waypoint[idx], list(self.leg_names),
                           self.name, self.frame, self.kind)

    def legs(self) -> list[tuple[int, str, np.ndarray]]:
        """``(leg index, leg name, sample indices)`` of every non-empty leg, in order."""
        out = []
        for k, nm in enumerate(self.leg_names):
            idx = np.flatnonzero(self.leg == k)
            if len(idx):
                out.append((k, nm, idx))
        return out


def one_line(text: str) -> str:
    """``text`` with every run of whitespace (newlines too) as one space: safe in a comment line."""
    return " ".join(str(text).split())


def _arc_times(xyz: np.ndarray, speed_m_s: float) -> np.ndarray:
    d = np.linalg.norm(np.diff(xyz, axis=0), axis=1) if len(xyz) > 1 else np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(d)]) / speed_m_s


def _flag_nearest(samples: np.ndarray, points: np.ndarray) -> np.ndarray:
    """True at the sample nearest each point (exact for samples that contain the points), and at both ends."""
    flags = np.zeros(len(samples), dtype=bool)
    if not len(samples):
        return flags
    if len(points):
        from scipy.spatial import cKDTree

        _, idx = cKDTree(samples).query(points)
        flags[np.asarray(idx, dtype=np.int64)] = True
    flags[0] = flags[-1] = True
    return flags


def track_of_plan(setup: Any, result: Any) -> ExportTrack:
    """The planned path of ``result`` as one leg, timed at the speed it was planned for.

    Parameters
    ----------
    setup : ftastar.pipeline.Setup
        The prepared scenario (its world gives the frame).
    result : ftastar.planners.PlanResult
        A plan; every sample of ``result.samples`` is exported, the samples nearest
        ``result.waypoints`` (the planner's nodes, which lie on the samples) are
        flagged as waypoints.  Speed: ``result.stats["planned_speed_m_s"]`` when the
        planner slowed down, else the vehicle's cruise speed; times are arc length
        over that speed.
    """
    S = np.asarray(result.samples, dtype=np.float64).reshape(-1, 3)
    speed = float((result.stats or {}).get("planned_speed_m_s") or setup.limits.cruise_speed_m_s)
    n = len(S)
    if result.headings_rad is not None and len(result.headings_rad) == n:
        psi, theta = np.asarray(result.headings_rad), np.asarray(result.pitch_rad)
    else:
        from ..path.polyline import headings_and_pitch

        psi, theta = headings_and_pitch(S)
    return ExportTrack(S, _arc_times(S, speed), np.full(n, speed), psi, theta, np.zeros(n, dtype=np.int64),
                       _flag_nearest(S, np.asarray(result.waypoints, dtype=np.float64).reshape(-1, 3)),
                       [str(result.planner)], f"{setup.scenario.name} {result.planner} plan", frame_of(setup), "plan")


def track_of_flight(setup: Any, result: Any, flight: Any) -> ExportTrack:
    """The flown trajectory of ``flight`` (a :class:`~ftastar.vehicle.result.TrackResult`) as one leg.

    Every recorded sample; time from the simulation, speed over ground
    (``||ground_velocity||``), heading the hull's ``psi``, pitch the flight-path angle
    ``atan2(w, sqrt(u^2 + v^2))``.  The samples nearest the plan's waypoints (``result``)
    are flagged.
    """
    P = np.asarray(flight.position, dtype=np.float64)
    n = len(P)
    u, v, w = flight.nu[:, 0], flight.nu[:, 1], flight.nu[:, 2]
    speed = np.linalg.norm(flight.ground_velocity, axis=1)
    psi = np.arctan2(np.sin(flight.eta[:, 3]), np.cos(flight.eta[:, 3]))
    return ExportTrack(P, np.asarray(flight.t, dtype=np.float64), speed, psi, np.arctan2(w, np.hypot(u, v)),
                       np.zeros(n, dtype=np.int64),
                       _flag_nearest(P, np.asarray(result.waypoints, dtype=np.float64).reshape(-1, 3)),
                       [str(result.planner)], f"{setup.scenario.name} {result.planner} flight", frame_of(setup),
                       "flight")
