"""CLI contract of the search: voxelbench input (exit 2, file:line), and Ctrl-C during a compiled search (exit 130)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from contract import ROOT, assert_contract, default_signals, run_cli

VOX = ROOT.parent / "shared" / "benchmarks" / "voxel3d"

# 5 x 4 x 3 voxels, (1, 1, 1) and (4, 3, 2) blocked
MAP = "voxel 5 4 3\n1 1 1\n4 3 2\n"
GOOD = "0 0 0 0 0 2 2.0 1.0"


def _files(tmp_path: Path, lines: list[str], header: str = "version 1\nm.3dmap\n") -> tuple[str, str]:
    m = tmp_path / "m.3dmap"
    m.write_text(MAP)
    s = tmp_path / "m.3dscen"
    s.write_text(header + "\n".join(lines) + "\n")
    return str(m), str(s)


def test_voxelbench_good_file_is_ok(tmp_path):
    m, s = _files(tmp_path, [GOOD, "2 0 0 0 0 0 2 1.0"])
    proc = run_cli(["voxelbench", m, s])
    assert proc.returncode == 0, proc.stderr.decode()
    assert b"mismatches=0" in proc.stdout


BAD_LINES = {
    "x out of range": ("5 0 0 3 2 1 3.82842712 1.0", "outside the map"),
    "far out of range": ("0 0 0 3 2 100000 3.82842712 1.0", "outside the map"),
    "negative start": ("-1 0 0 3 2 1 3.82842712 1.0", "outside the map"),
    "off-by-one goal y": ("0 0 0 3 4 1 3.82842712 1.0", "outside the map"),
    "blocked start": ("1 1 1 3 2 1 3.82842712 1.0", "blocked"),
    "blocked goal": ("0 0 0 4 3 2 3.82842712 1.0", "blocked"),
    "nan optimum": ("0 0 0 3 2 1 nan 1.0", "finite"),
    "inf optimum": ("0 0 0 3 2 1 inf 1.0", "finite"),
    "negative optimum": ("0 0 0 3 2 1 -2 1.0", "finite"),
    "not an integer": ("0 0 x 3 2 1 3.8 1.0", "integers"),
    "fractional voxel": ("0 0 0.5 3 2 1 3.8 1.0", "integers"),
    "seven columns": ("0 0 0 3 2 1 3.8", "8 fields"),
    "nine columns": ("0 0 0 3 2 1 3.8 1.0 7", "8 fields"),
}


@pytest.mark.parametrize("case", sorted(BAD_LINES))
def test_voxelbench_bad_scenario_line(tmp_path, case):
    line, what = BAD_LINES[case]
    m, s = _files(tmp_path, [GOOD, line])
    msg = assert_contract(run_cli(["voxelbench", m, s]), code=2, names=f"{s}:4")
    assert what in msg


@pytest.mark.parametrize("case", ["missing scen", "missing map", "bad version", "stride 0", "limit -1",
                                  "scen is a directory"])
def test_voxelbench_bad_files_and_options(tmp_path, case):
    m, s = _files(tmp_path, [GOOD])
    args = ["voxelbench", m, s]
    names = None
    if case == "missing scen":
        args[2] = str(tmp_path / "nope.3dscen")
        names = "nope.3dscen"
    elif case == "missing map":
        args[1] = str(tmp_path / "nope.3dmap")
        names = "nope.3dmap"
    elif case == "bad version":
        _, s = _files(tmp_path, [GOOD], header="version 2\nm.3dmap\n")
        names = f"{s}:1"
    elif case == "stride 0":
        args += ["--stride", "0"]
        names = "--stride"
    elif case == "limit -1":
        args += ["--limit", "-1"]
        names = "--limit"
    else:
        args[2] = str(tmp_path)
    assert_contract(run_cli(args), code=2, names=names)


# ------------------------------------------------------------------ interrupts
def _env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + e.get("PYTHONPATH", "")
    return e


def _interrupt_after_first_line(args: list[str], delay_s: float, sig=signal.SIGINT) -> tuple[int, str]:
    """Start ``python -m ftastar.cli.main ARGS``, send ``sig`` ``delay_s`` after its first stdout line."""
    p = subprocess.Popen([sys.executable, "-m", "ftastar.cli.main", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=_env(), preexec_fn=default_signals)
    try:
        assert p.stdout is not None
        first = p.stdout.readline()
        assert first, "the command ended before printing anything"
        time.sleep(delay_s)
        p.send_signal(sig)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return p.returncode, err.decode("utf-8", "replace")


@pytest.mark.slow
@pytest.mark.skipif(not (VOX / "DA1.3dmap").exists(), reason="MovingAI benchmark not available")
@pytest.mark.parametrize("sig,code_expected", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_voxelbench_search_exits_cleanly(sig, code_expected):
    """SIGINT/SIGTERM while the compiled A* runs (DA1 searches take ~50 ms each): one line, 130/143, no crash."""
    code, err = _interrupt_after_first_line(
        ["voxelbench", str(VOX / "DA1.3dmap"), str(VOX / "DA1.3dmap.3dscen"), "--stride", "50", "--limit", "200"],
        delay_s=0.7, sig=sig)
    for bad in ("Traceback", "SystemError", "Segmentation fault", "Fatal Python error"):
        assert bad not in err, err[-3000:]
    assert code == code_expected, f"exit {code}; stderr:\n{err[-3000:]}"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err


_LONG_SEARCH = r"""
import signal, sys
import numpy as np
from ftastar.search import HEUR_ZERO, CostModel, GridSearchSpace
from ftastar.world.grid import VoxelGrid

class Stop(Exception):
    pass

def handler(signum, frame):
    raise Stop()

n = int(sys.argv[1])
g = VoxelGrid((0, 0, 0), (1, 1, 1), (n, n, n))
b = g.new_padded(np.uint8, 0, border=1)
VoxelGrid.interior(b)[n // 2, :, : n - 2] = 1           # a wall with a slot along one edge
sp = GridSearchSpace(g, b)
small = sp.search((0, 0, 0), (3, 3, 3))                  # compile / load, allocate the buffers
dijkstra = CostModel(heuristic=HEUR_ZERO)
signal.signal(signal.SIGALRM, handler)
signal.setitimer(signal.ITIMER_REAL, float(sys.argv[2]))
try:
    sp.search((0, 0, 0), (n - 1, n - 1, 0), dijkstra)
    print("NOT INTERRUPTED")
except Stop:
    print("INTERRUPTED")
signal.setitimer(signal.ITIMER_REAL, 0)
again = sp.search((0, 0, 0), (3, 3, 3))
fresh = GridSearchSpace(g, b).search((0, 0, 0), (n - 1, 0, n - 1))
after = sp.search((0, 0, 0), (n - 1, 0, n - 1))
print(again.status, again.cost == small.cost, again.expanded == small.expanded,
      fresh.cost == after.cost, fresh.expanded == after.expanded, bool((fresh.voxels == after.voxels).all()))
"""


@pytest.mark.slow
def test_signal_during_search_raises_and_the_space_stays_correct():
    """A Python signal handler runs between kernel chunks; the next queries in the same space are exact."""
    p = subprocess.run([sys.executable, "-c", _LONG_SEARCH, "160", "0.3"], capture_output=True, text=True,
                       env=_env(), timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    out = p.stdout.split()
    assert out[0] == "INTERRUPTED", p.stdout
    assert out[1:] == ["found", "True", "True", "True", "True", "True"], p.stdout
