"""Plan across a real seabed (the Strait of Juan de Fuca) keeping 10 m above the bottom.

Run: python examples/terrain.py
"""

import ftastar

plan = ftastar.plan("juan-de-fuca", planner="astar")
print(f"length {plan.length_m / 1000:.1f} km, min altitude above the seabed {plan.to_dict()['min_altitude_m']:.1f} m")
lat, lon, depth = plan.waypoints_latlon[0]
print(f"first waypoint {lat:.4f} N {-lon:.4f} W at {depth:.0f} m depth; {len(plan.waypoints_latlon)} waypoints")
