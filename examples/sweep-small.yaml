# A small sweep: 3 difficulty levels x 4 generated worlds x four deterministic planners (one with
# a two-point parameter grid) = 60 runs, about 20 s on 2 cores.
#   ftastar sweep examples/sweep-small.yaml --db out/small.sqlite
#   ftastar results out/small.sqlite --summary
name: small
description: "FT-A* variants vs A* on small generated worlds of growing obstacle count"
scenarios:
  - generate: {obstacles: [4, 12, 24], count: 4, seed0: 0}
planners:
  - astar
  - ft-astar
  - {name: ft-astar-risk, grid: {lam: [1, 4]}}
  - improved-ft-astar
seeds: [0]
timeout_s: 60
