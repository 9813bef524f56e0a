"""Compare planners on a paper condition and write the paper-style Table 4 (Markdown and CSV).

Run: python examples/compare.py [OUT_DIR]   (default: a temporary directory)
"""

import sys
import tempfile
from pathlib import Path

from ftastar.experiments.compare import run_compare, write_tables

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="ftastar-compare-"))
cells = run_compare(["paper-6"], ["astar", "ft-astar", "improved-ft-astar"], seeds=1, progress=False)
md, csv = write_tables(cells, out, seeds=1)
print(f"Table 4 for paper-6 written to {md} and {csv}")
for cell in cells:
    s = cell.summary()
    print(f"  {cell.planner:18s} success {s['success_rate']:.0%}  collision-free {s['collision_free']}  "
          f"length {s['length_m']:.1f} m")
