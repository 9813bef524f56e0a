# The replanning study of docs/replanning.md (issue #16): generated worlds whose prior chart misses
# 30 % of the obstacles and has 10 % shifted by 10 m. Each world is flown twice against the truth:
# blind (the prior plan, no sensing) and with the forward-looking sonar on, updating the map and
# replanning (D* Lite repairs + the improved FT-A*'s pruning and Dubins smoothing).
#   ftastar sweep examples/sweep-replanning.yaml --db out/replanning.sqlite --workers 2
#   ftastar results out/replanning.sqlite --by planner
#   python benchmarks/study_replanning.py --db out/replanning.sqlite          (the table of docs/replanning.md)
name: replanning
description: "Blind vs replanning flights on wrong prior maps (30 % of obstacles missing, 10 % shifted by 10 m)"
scenarios:
  - generate: {size: [150, 150, 60], obstacles: 30, size_range: [6, 20], count: 200, seed0: 0,
               map_error: {drop_fraction: 0.3, shift_fraction: 0.1, shift_m: 10.0}}
planners:
  - {name: improved-ft-astar, flight: blind}
  - {name: improved-ft-astar, flight: replan}
seeds: [0]
timeout_s: 600
