"""Plan the bundled paper-6 scenario with FT-A* and the improved FT-A*, and compare them.

Run: python examples/plan.py
"""

import ftastar

setup = ftastar.prepare("paper-6")  # build the world once; plans on it share its safety field
for planner in ("ft-astar", "improved-ft-astar"):
    plan = ftastar.plan(setup, planner=planner)
    m = plan.metrics
    print(f"{planner:18s} found={plan.found} length={plan.length_m:.1f} m waypoints={len(plan.waypoints_m)} "
          f"min clearance={m['min_clearance_m']:.2f} m planner time={plan.result.total_time_s:.2f} s")

# a planner's declared parameters, and one set from Python
print(ftastar.describe_params("improved-ft-astar").splitlines()[0])
strong = ftastar.plan(setup, planner="improved-ft-astar", amplitude=20)
print(f"amplitude 20: length={strong.length_m:.1f} m min clearance={strong.metrics['min_clearance_m']:.2f} m")
