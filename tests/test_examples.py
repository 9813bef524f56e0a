"""Every script in examples/ runs from a clean process and prints what it promises."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

#: what each example must print (a check that it did its job, not only that it exited 0)
EXPECT = {
    "plan.py": ["ft-astar", "improved-ft-astar", "found=True", "amplitude 20"],
    "track.py": ["reached goal: True"],
    "terrain.py": ["km, min altitude above the seabed", "first waypoint"],
    "compare.py": ["Table 4"],
    "sweep.py": ["runs"],
}


def test_every_example_has_an_expectation():
    assert EXAMPLES and {p.name for p in EXAMPLES} <= set(EXPECT), "add the new example to EXPECT"


@pytest.mark.slow
@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(script, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path,
                          env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for token in EXPECT[script.name]:
        assert token in proc.stdout, f"{script.name} did not print {token!r}:\n{proc.stdout[-2000:]}"
