"""The mission result: one row per leg (and per planned transit) and the whole path as one array.

Rows are what ``ftastar mission`` prints; the path arrays are what the exporters and
the flight use: every sample (metres, local frame), its row (``leg_index``), a
waypoint flag (the ends of every piece: transits, survey lines, turns, detours), the
speed it is flown at and the time it is reached.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..formatting import fmt_table, jsonable
from ..path.polyline import headings_and_pitch

__all__ = ["LEG_COLUMNS", "LegResult", "MissionResult", "leg_table"]

#: Columns of the printed per-leg table.
LEG_COLUMNS = ("#", "leg", "kind", "status", "length m", "time s", "energy kJ", "min clear m", "speed m/s")


@dataclass
class LegResult:
    """One row: a mission leg, or the transit planned before it.

    Attributes
    ----------
    name, kind : str
        ``kind`` is ``goto``, ``transit``, ``survey``, ``loiter``, ``surface``.
    status : str
        ``ok``; ``partial`` (a survey that skipped blocked lines or parts); ``no_path``.
    length_m, time_s, energy_j : float
        Along the path; time at the through-water ``speed_m_s`` (plus any hold; in a current from
        ``path_travel``); energy = the vehicle's electrical power at that speed (``AUV4DOF.power_w``)
        times the time.
    min_clearance_m : float
        Smallest distance of the leg's samples to an obstacle or the seabed (nan without samples).
    heading_jump_deg : float or None
        For a planned piece: the angle between the heading it started from and its first
        segment (heading continuity; None where no heading was imposed).
    details : dict
        Leg-specific numbers (survey: lines, bearing, coverage, skipped/detoured parts).
    """

    index: int
    name: str
    kind: str
    status: str = "ok"
    length_m: float = 0.0
    time_s: float = 0.0
    energy_j: float = 0.0
    min_clearance_m: float = float("nan")
    speed_m_s: float = 0.0
    message: str = ""
    heading_jump_deg: float | None = None
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return jsonable({k: getattr(self, k) for k in ("index", "name", "kind", "status", "length_m", "time_s",
                                                       "energy_j", "min_clearance_m", "speed_m_s", "message",
                                                       "heading_jump_deg", "details")})


@dataclass
class MissionResult:
    """Everything :func:`ftastar.mission.plan_mission` computed."""

    name: str
    planner: str
    legs: list[LegResult]
    samples: np.ndarray
    leg_index: np.ndarray
    waypoint: np.ndarray
    speed_m_s: np.ndarray
    t_s: np.ndarray
    setup: Any = None
    frame: Any = None
    planning_time_s: float = 0.0

    @property
    def found(self) -> bool:
        """True when every leg has a path (``partial`` surveys count: their gaps are reported)."""
        return all(leg.status != "no_path" for leg in self.legs)

    @property
    def length_m(self) -> float:
        return float(sum(leg.length_m for leg in self.legs))

    @property
    def time_s(self) -> float:
        return float(sum(leg.time_s for leg in self.legs))

    @property
    def energy_j(self) -> float:
        return float(sum(leg.energy_j for leg in self.legs))

    def headings(self) -> tuple[np.ndarray, np.ndarray]:
        """Heading (radians from +x ccw) and pitch (radians) at every sample."""
        if len(self.samples) < 2:
            return np.zeros(len(self.samples)), np.zeros(len(self.samples))
        return headings_and_pitch(self.samples)

    def export_track(self) -> Any:
        """The whole mission as one multi-leg :class:`ftastar.export.ExportTrack` (a leg per row)."""
        from ..export import ExportTrack

        h, p = self.headings()
        return ExportTrack(self.samples.copy(), self.t_s.copy(), self.speed_m_s.copy(), h, p, self.leg_index.copy(),
                           self.waypoint.copy(), [leg.name for leg in self.legs], f"{self.name} mission plan", self.frame,
                           "plan")

    def flight_track(self, flight: Any) -> Any:
        """A flight of the mission's path as a multi-leg ExportTrack: each sample gets the leg of the nearest plan sample.

        The nearest plan sample is searched forward only (a path that crosses itself keeps its leg order).
        """
        from ..export import track_of_flight
        from ..planners import PlanResult

        res = PlanResult("mission", "found", waypoints=self.samples[self.waypoint], samples=self.samples)
        tr = track_of_flight(self.setup, res, flight)
        legs = np.empty(len(tr.xyz), np.int64)
        j = 0
        S = self.samples
        window = 400
        for i, q in enumerate(tr.xyz):
            hi = min(len(S), j + window)
            j = j + int(np.argmin(np.linalg.norm(S[j:hi] - q, axis=1)))
            legs[i] = self.leg_index[j]
        tr.leg = legs
        tr.leg_names = [leg.name for leg in self.legs]
        tr.name = f"{self.name} mission flight"
        return tr

    def to_json(self, with_samples: bool = True) -> dict:
        """The JSON object of ``ftastar mission --json`` (and ``mission.json``)."""
        out: dict[str, Any] = {
            "mission": self.name,
            "planner": self.planner,
            "found": self.found,
            "length_m": self.length_m,
            "time_s": self.time_s,
            "energy_j": self.energy_j,
            "min_clearance_m": min((leg.min_clearance_m for leg in self.legs if np.isfinite(leg.min_clearance_m)),
                                   default=None),
            "planning_time_s": self.planning_time_s,
            "legs": [leg.to_dict() for leg in self.legs],
        }
        if self.frame is not None:
            out["frame"] = self.frame.describe()
        if with_samples:
            out["samples"] = np.round(self.samples, 4).tolist()
            out["samples_leg"] = self.leg_index.tolist()
            out["samples_waypoint"] = self.waypoint.tolist()
            out["samples_t_s"] = np.round(self.t_s, 3).tolist()
            if self.frame is not None and len(self.samples):
                lat, lon, depth = self.frame.to_latlon(self.samples)
                out["samples_latlon"] = np.column_stack([np.round(lat, 8), np.round(lon, 8), np.round(depth, 3)]).tolist()
        return jsonable(out)


def leg_table(result: MissionResult) -> str:
    """The per-leg table ``ftastar mission`` prints, with a total row."""
    rows = [[str(leg.index), leg.name, leg.kind, leg.status, fmt_table(leg.length_m, 1), fmt_table(leg.time_s, 1),
             fmt_table(leg.energy_j / 1e3, 1), fmt_table(leg.min_clearance_m, 2), fmt_table(leg.speed_m_s, 2)]
            for leg in result.legs]
    clear = [leg.min_clearance_m for leg in result.legs if np.isfinite(leg.min_clearance_m)]
    rows.append(["", "total", "", "ok" if result.found else "no_path", fmt_table(result.length_m, 1),
                 fmt_table(result.time_s, 1), fmt_table(result.energy_j / 1e3, 1),
                 fmt_table(min(clear) if clear else None, 2), ""])
    widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(LEG_COLUMNS)]
    lines = ["  ".join(c.rjust(w) if i >= 4 else c.ljust(w) for i, (c, w) in enumerate(zip(LEG_COLUMNS, widths)))]
    for r in rows:
        lines.append("  ".join(v.rjust(w) if i >= 4 else v.ljust(w) for i, (v, w) in enumerate(zip(r, widths))))
    return "\n".join(line.rstrip() for line in lines)
