"""Run a small sweep from Python and summarise its results database.

Two generated difficulty levels x 2 worlds x two planners = 8 runs on a local
dask cluster of one worker (about 20 s).  The same as

    ftastar sweep spec.yaml --db results.sqlite --workers 1
    ftastar results results.sqlite --summary
"""

import tempfile
from pathlib import Path

import yaml

from ftastar.experiments.store import ResultStore, format_summary, summarize
from ftastar.experiments.sweep import run_sweep

if __name__ == "__main__":  # the local cluster spawns processes: guard the script
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.yaml"
        spec.write_text(yaml.safe_dump({
            "name": "example",
            "scenarios": [{"generate": {"obstacles": [3, 8], "count": 2, "size": [60, 60, 30]}}],
            "planners": ["astar", "ft-astar"],
            "timeout_s": 120,
        }))
        db = Path(tmp) / "results.sqlite"
        outcome = run_sweep(spec, db=db, workers=1, progress=False)
        print(f"{outcome.new} new runs of {outcome.planned} planned; statuses {outcome.counts}")
        store = ResultStore(db, readonly=True)
        try:
            df = store.dataframe()
        finally:
            store.close()
        metrics = ("length_m", "min_clearance_m")
        print(format_summary(summarize(df, "n_obstacles", metrics), "n_obstacles", metrics))
