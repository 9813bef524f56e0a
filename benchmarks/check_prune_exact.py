"""Check: the bounded eq. 27 pruning keeps exactly the waypoints of the two-walk pruning, on the replan bench.

usage: PYTHONPATH=src .venv/bin/python benchmarks/check_prune_exact.py [bench_replan.py options]

Runs ``benchmarks/bench_replan.py`` (same options) with the improved FT-A*'s pruning wrapped: each
call also runs the eager reference (:func:`ftastar.path.prune.prune_indices` with the field: a full
collision walk, then a full field-maximum walk of every free shortcut, all blocks filled by
:func:`ftastar.fields.safety.with_field_blocks`) and compares the kept indices.  Prints the count of
calls and of mismatches; exit 1 on any mismatch.  E.g. ``--scenario paper-6 --replans 20``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import ftastar.planners.improved_ft_astar as ifa
from ftastar.fields.safety import SafetyField, with_field_blocks
from ftastar.path import prune

calls = {"n": 0, "mismatches": 0}
_bounded = prune.prune_waypoints


def _both(world, waypoints_m, field=None, tol: float = 0.02):
    got = _bounded(world, waypoints_m, field, tol)
    P = np.ascontiguousarray(waypoints_m, dtype=np.float64)
    if isinstance(field, SafetyField) and len(P) > 2:
        ref = with_field_blocks(field, lambda v: prune.prune_indices(world.occupancy, v, True, P, float(tol)))
        calls["n"] += 1
        if not np.array_equal(got, ref):
            calls["mismatches"] += 1
            print(f"MISMATCH ({len(P)} waypoints): bounded {got.tolist()} vs two-walk {ref.tolist()}", file=sys.stderr)
    return got


def main(argv=None) -> int:
    ifa.prune_waypoints = _both
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_replan

    bench_replan.main(argv)
    print(f"pruning calls compared: {calls['n']}, mismatches: {calls['mismatches']}")
    return 1 if calls["mismatches"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
