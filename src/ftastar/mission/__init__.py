"""Missions: a mission file's legs (goto, survey, loiter, surface) planned into one multi-leg path.

``load_mission(path)`` reads and validates a mission file, ``plan_mission(mission)``
plans it (:class:`MissionResult`: a row per leg, the whole path with leg indices and
waypoint flags); docs/missions.md describes the file and the choices made.
"""

from .plan import plan_mission, plan_prepared
from .result import LegResult, MissionResult, leg_table
from .schema import LEG_TYPES, MissionSpec, load_mission, mission_from_dict
from .setup import MissionSetup, prepare_mission

__all__ = ["LEG_TYPES", "LegResult", "MissionResult", "MissionSetup", "MissionSpec", "leg_table", "load_mission",
           "mission_from_dict", "plan_mission", "plan_prepared", "prepare_mission"]
