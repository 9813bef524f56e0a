"""The goal region's share of the bad-input campaign (issue #16): exit 2, one line naming the field.

Each case is ``ftastar plan`` on a small box world whose ``goal_region`` (or goal) is wrong; the
checks run before any search, so each case is quick.
"""

from pathlib import Path

import pytest
import yaml

from contract import assert_contract, run_cli

WORLD = {"size": [40, 30, 20], "resolution": 1.0,
         "obstacles": [{"type": "box", "min": [25, 5, 2], "max": [35, 25, 18]}]}

# (id, the scenario's goal keys, the substring the message must contain)
CASES = [
    ("outside-world", {"goal_region": {"type": "sphere", "centre": [100, 100, 100], "radius": 5}}, "goal_region"),
    ("inside-obstacle", {"goal_region": {"type": "box", "min": [28, 10, 6], "max": [32, 20, 14]}}, "goal_region"),
    ("zero-radius", {"goal_region": {"type": "sphere", "centre": [10, 10, 10], "radius": 0}}, "goal_region.radius"),
    ("negative-radius", {"goal_region": {"type": "sphere", "centre": [10, 10, 10], "radius": -2}},
     "goal_region.radius"),
    ("inverted-box", {"goal_region": {"type": "box", "min": [10, 10, 10], "max": [5, 15, 15]}}, "goal_region"),
    ("polygon-two-vertices", {"goal_region": {"type": "polygon", "xy": [[5, 5], [10, 5]], "z": [5, 10]}},
     "goal_region.xy"),
    ("polygon-self-intersecting", {"goal_region": {"type": "polygon", "xy": [[5, 5], [15, 15], [15, 5], [5, 15]],
                                                   "z": [5, 10]}}, "goal_region.xy"),
    ("latlon-without-frame", {"goal_region": {"type": "polygon", "latlon": [[48.1, -123.1], [48.1, -123.0],
                                                                            [48.2, -123.0]], "depth": [5, 10]}},
     "goal_region.latlon"),
    ("empty-depth-band", {"goal_region": {"type": "polygon", "latlon": [[48.1, -123.1], [48.1, -123.0],
                                                                        [48.2, -123.0]], "depth": [10, 10]}},
     "goal_region.depth"),
    ("empty-z-band", {"goal_region": {"type": "polygon", "xy": [[5, 5], [15, 5], [10, 15]], "z": [8, 3]}},
     "goal_region.z"),
    ("goal-and-region", {"goal": [15, 15, 10], "goal_region": {"type": "sphere", "centre": [10, 10, 10],
                                                                "radius": 3}}, "goal_region"),
    ("goal-latlon-and-region", {"goal_latlon": [48.1, -123.1, 5], "goal_region": {"type": "sphere",
                                                                                   "centre": [10, 10, 10],
                                                                                   "radius": 3}}, "goal_region"),
    ("polygon-xy-and-latlon", {"goal_region": {"type": "polygon", "xy": [[5, 5], [15, 5], [10, 15]], "z": [3, 8],
                                               "latlon": [[48.1, -123.1], [48.1, -123.0], [48.2, -123.0]]}},
     "goal_region"),
    ("sphere-missing-radius", {"goal_region": {"type": "sphere", "centre": [10, 10, 10]}}, "goal_region"),
    ("unknown-type", {"goal_region": {"type": "cone", "centre": [10, 10, 10], "radius": 3}}, "goal_region.type"),
    ("unknown-key", {"goal_region": {"type": "sphere", "centre": [10, 10, 10], "radius": 3, "colour": "red"}},
     "goal_region.colour"),
    ("no-voxel-centre", {"goal_region": {"type": "sphere", "centre": [10.0, 10.0, 10.0], "radius": 0.2}},
     "goal_region"),
]


@pytest.mark.parametrize("keys,names", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_goal_region_is_one_line_exit_2(tmp_path: Path, keys: dict, names: str):
    sc = {"name": "bad-region", "world": WORLD, "start": [5, 5, 10], **keys}
    p = tmp_path / "sc.yaml"
    p.write_text(yaml.safe_dump(sc))
    proc = run_cli(["plan", str(p)])
    assert_contract(proc, code=2, names=names, out_dir=tmp_path)
