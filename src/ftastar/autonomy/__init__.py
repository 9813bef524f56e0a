"""Autonomy: the closed loop a vehicle runs on a wrong map -- sense, update the map, replan, fly (issue #16).

:func:`~ftastar.autonomy.loop.fly_with_replanning` flies a scenario's plan on the vehicle model in
its *truth* world, pings the sonar against the truth, fuses the pings into the vehicle's map
(:mod:`ftastar.sensing`), rebuilds only the changed blocks (:mod:`ftastar.world.update`) and replans
(:class:`ftastar.planners.replan.Replanner`) when the path ahead is blocked.
"""

from .loop import ReplanFlight, ReplanSettings, fly_with_replanning

__all__ = ["ReplanFlight", "ReplanSettings", "fly_with_replanning"]
