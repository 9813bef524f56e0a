# Failures are data: a planner that never returns (spins in numba code), one that raises, one that
# segfaults its process, next to A*; and a world whose start lies inside an obstacle.
# Every run becomes a row (timeout / error / error / found; infeasible for the bad world) and the
# worker keeps going.  Run from the repository root:
#   ftastar sweep examples/sweep-faults.yaml --db out/faults.sqlite --workers 1
name: faults
scenarios:
  - generate: {obstacles: 6, size: [60, 60, 30], count: 1}
  - generate: {obstacles: 300, size: [60, 60, 40], size_range: [5, 9], endpoint_margin_m: 5,
               endpoint_clearance_m: 0.0, max_tries: 1, count: 1}
planners:
  - test-spin
  - test-crash
  - test-segv
  - astar
imports: [../tests/sweep_test_planners.py]   # relative to this file
timeout_s: 3
