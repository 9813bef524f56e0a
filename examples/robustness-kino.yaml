# The robustness study of docs/sweeps.md rerun with the kinodynamic planners (issue #14): the same
# generated worlds (10 to 160 obstacles, 120 x 120 x 60 m at 1 m voxels, generator seeds 0..),
# hybrid-ft-astar, the improved FT-A* (now with its kinodynamic fallback) and OMPL's RRT* in the
# Vana-Owen state space.  benchmarks/bench_kino.py --rows robust runs the same worlds and also
# re-checks every path with path.verify.check_flyable.
#   ftastar sweep examples/robustness-kino.yaml --db out/robustness-kino.sqlite
#   ftastar results out/robustness-kino.sqlite --summary
name: robustness-kino
description: "Success of the kinodynamic planners as clutter grows"
scenarios:
  - generate: {obstacles: [10, 20, 40, 80, 160], count: 10, seed0: 0}
planners:
  - astar
  - hybrid-ft-astar
  - improved-ft-astar
  - {name: "ompl-kino:RRTstar", params: {max_time_s: 10}}
seeds: [0]
timeout_s: 180
