"""Start and goal headings are honoured by the improved FT-A*'s smoothing and reported as bearings (issue #17)."""

from __future__ import annotations

import pytest

from ftastar.pipeline import prepare, result_json, run
from ftastar.world.scenario import scenario_from_dict


@pytest.mark.parametrize("start_deg, goal_deg", [(90.0, None), (None, -90.0)])
def test_requested_end_headings_are_flown_and_reported(start_deg, goal_deg):
    d = {"name": "hd", "world": {"size": [200, 120, 40]}, "start": [20, 60, 20], "goal": [180, 60, 20],
         "planner": {"name": "improved-ft-astar"}}
    if start_deg is not None:
        d["start_heading_deg"] = start_deg
    if goal_deg is not None:
        d["goal_heading_deg"] = goal_deg
    setup = prepare(scenario_from_dict(d))
    result, metrics = run(setup)
    o = result_json(setup, result, metrics)
    assert o["found"]
    # heading from +x counter-clockwise -> compass bearing from north (no frame: grid north)
    def bearing(h):
        return (90.0 - h) % 360.0

    if start_deg is not None:
        assert o["start_heading_requested_deg"] == start_deg
        assert abs((o["path_start_bearing_deg"] - bearing(start_deg) + 180) % 360 - 180) < 1.0
    if goal_deg is not None:
        assert o["goal_heading_requested_deg"] == goal_deg
        assert abs((o["path_end_bearing_deg"] - bearing(goal_deg) + 180) % 360 - 180) < 1.0
    # the unconstrained end is reported too, with no requested heading
    free = "goal" if goal_deg is None else "start"
    assert o[f"{free}_heading_requested_deg"] is None
    assert 0.0 <= o["path_end_bearing_deg" if free == "goal" else "path_start_bearing_deg"] < 360.0
