# The robustness study of docs/sweeps.md: 5 planners x 200 generated worlds (40 per difficulty level,
# 10 to 160 obstacles in a 120 x 120 x 60 m box at 1 m voxels) = 1,000 runs.
#   ftastar sweep examples/robustness.yaml --db out/robustness.sqlite
#   ftastar results out/robustness.sqlite --summary
#   ftastar results out/robustness.sqlite --plot docs/img/robustness.png
name: robustness
description: "Success rate and path-quality spread of A*, FT-A*, risk FT-A*, improved FT-A* and RRT* as clutter grows"
scenarios:
  - generate: {obstacles: [10, 20, 40, 80, 160], count: 40, seed0: 0}
planners:
  - astar
  - ft-astar
  - ft-astar-risk
  - improved-ft-astar
  # an iteration budget (not a time budget) keeps RRT* reproducible for a given seed
  - {name: rrt-star, params: {max_iterations: 20000, max_time_s: null}}
seeds: [0]
timeout_s: 120
