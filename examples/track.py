"""Plan a small scenario given as a dict, then fly the path on the PX-210 model.

Run: python examples/track.py
"""

import ftastar

scenario = {
    "name": "two-pillars",
    "world": {"size": [240, 160, 60], "resolution": 2.0, "obstacles": [
        {"type": "cylinder", "center": [90, 60], "radius": 15, "z_min": 0, "z_max": 60},
        {"type": "cylinder", "center": [160, 100], "radius": 15, "z_min": 0, "z_max": 60},
    ]},
    "start": [15, 20, 20],
    "goal": [225, 140, 30],
    "vehicle": {"model": "px210"},
}

flight = ftastar.track(scenario, planner="improved-ft-astar")
tr = flight.track
print(f"planned {flight.plan.length_m:.1f} m at {flight.plan.result.stats['planned_speed_m_s']:.2f} m/s; "
      f"reached goal: {flight.reached_goal}; time {tr.time_to_goal_s:.1f} s; "
      f"max cross-track {tr.max_cross_track_error_m:.2f} m; min clearance flown {tr.min_clearance_flown_m:.2f} m")
