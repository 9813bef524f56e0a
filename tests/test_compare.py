"""``ftastar compare``: every path collision-free (checked independently), reproducible tables."""

import numpy as np
import pytest
import yaml

from ftastar.experiments.compare import run_compare, write_figures, write_tables


def scenario(tmp_path, name, n_obstacles):
    rng = np.random.default_rng(n_obstacles)
    obs = [{"type": "sphere", "center": rng.uniform(20, 60, 3).round(1).tolist(), "radius": 6.0}
           for _ in range(n_obstacles)]
    d = {"name": name, "world": {"size": [80, 80, 80], "resolution": 1.0, "obstacles": obs},
         "start": [5, 5, 5], "goal": [75, 75, 75], "vehicle": {"model": "px210"}}
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(d))
    return str(p)


PARAMS = {"rrt-star": {"max_iterations": 3000}, "rrt": {"max_iterations": 3000},
          "aco": {"max_iterations": 10, "n_ants": 10}, "eaco": {"max_iterations": 10, "n_ants": 10}}
PLANNERS = ["astar", "ft-astar-risk", "rrt", "rrt-star", "aco", "eaco"]


@pytest.mark.slow
def test_compare_paths_are_collision_free_and_tables_reproducible(tmp_path):
    scen = [scenario(tmp_path, "c3", 3), scenario(tmp_path, "c5", 5)]
    cells = run_compare(scen, PLANNERS, seeds=2, progress=False, params=PARAMS)
    assert len(cells) == len(scen) * len(PLANNERS)
    for c in cells:
        setup = c.setup
        assert c.runs and all(r["found"] for r in c.runs), (c.scenario, c.planner)
        # independent check: dense samples of the final path keep radius + margin from the raw obstacles
        S = c.best.samples
        t = np.linspace(0, 1, 5)[:, None, None]
        dense = (S[:-1][None] + t * (S[1:] - S[:-1])[None]).reshape(-1, 3)
        clearance = setup.world.clearance(dense)
        assert clearance.min() >= setup.limits.radius_m + 1.0 - 1e-6, (c.scenario, c.planner, clearance.min())
    md, csv = write_tables(cells, tmp_path / "a", seeds=2)
    figs = write_figures(cells, tmp_path / "a")
    assert md.is_file() and csv.is_file() and all(f.stat().st_size > 20_000 for f in figs)
    # the same seeds give the same table (timings aside)
    again = run_compare(scen, PLANNERS, seeds=2, progress=False, params=PARAMS)
    for a, b in zip(cells, again):
        for ra, rb in zip(a.runs, b.runs):
            for k in ("length_m", "expanded_nodes", "min_clearance_m", "n_waypoints", "risk_integral"):
                assert ra[k] == rb[k], (a.planner, k)


def test_names_cannot_inject_formulas_or_headings(tmp_path):
    """A scenario's ``name:`` reaches table4.csv and table4.md escaped (CSV formula, Markdown heading/cell)."""
    import csv

    evil = '=HYPERLINK("http://x")|cmd\n# injected heading'
    p = tmp_path / "evil.yaml"
    p.write_text(yaml.safe_dump({"name": evil, "world": {"size": [40, 30, 20], "resolution": 1.0, "obstacles": []},
                                 "start": [5, 5, 10], "goal": [35, 25, 10], "vehicle": {"model": "px210"}}))
    cells = run_compare([str(p)], ["astar"], seeds=1, progress=False)
    assert cells[0].scenario == evil
    md, csv_path = write_tables(cells, tmp_path / "t", seeds=1)
    with open(csv_path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["scenario"] == "'" + evil  # a spreadsheet shows it as text
    assert rows[0]["planner"] == "astar"
    lines = md.read_text().splitlines()
    assert not any(ln.startswith("# injected") for ln in lines)
    heading = [ln for ln in lines if ln.startswith("## ")]
    assert heading == ['## =HYPERLINK("http://x")\\|cmd # injected heading']


def test_csv_cells_keep_numbers_and_quote_formulas():
    from ftastar.experiments.compare import csv_cell, md_cell

    assert [csv_cell(v) for v in ("=1+1", "+x", "-x", "@x", "\tx", "\rx", "ok")] == [
        "'=1+1", "'+x", "'-x", "'@x", "'\tx", "'\rx", "ok"]
    assert csv_cell(-1.5) == -1.5 and csv_cell(None) is None
    assert md_cell("a|b\nc") == "a\\|b c"
