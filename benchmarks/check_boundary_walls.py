"""Evidence for the next #16 fix: the study's failing worlds flown again with the world's faces as walls.

Each seed's world is generated exactly as the study's (``examples/sweep-replanning.yaml``); six 10 m box
slabs just outside the world's faces are added to both the chart (``world.obstacles``) and the truth,
so the faces are inflated and field-repelling like any obstacle (and touching one counts as a
collision); the world is then flown with ``ftastar track --replan --planner improved-ft-astar --json``.
A stand-in for a proper world option (docs/next-steps.md, "What #16 left"), not the fix itself.

    python benchmarks/check_boundary_walls.py 77 80 109 114 121 134 162 193 [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

GENERATE = ["--size", "150", "150", "60", "--obstacles", "30", "--size-range", "6", "20",
            "--map-error", "drop_fraction=0.3,shift_fraction=0.1,shift_m=10"]
SLAB_M = 10.0


def face_slabs(size) -> list[dict]:
    """Six boxes of SLAB_M metres just outside the faces of a world [0, size] (metres)."""
    sx, sy, sz = (float(v) for v in size)
    w = SLAB_M
    return [{"type": "box", "min": [-w, -w, -w], "max": [0.0, sy + w, sz + w]},
            {"type": "box", "min": [sx, -w, -w], "max": [sx + w, sy + w, sz + w]},
            {"type": "box", "min": [-w, -w, -w], "max": [sx + w, 0.0, sz + w]},
            {"type": "box", "min": [-w, sy, -w], "max": [sx + w, sy + w, sz + w]},
            {"type": "box", "min": [-w, -w, -w], "max": [sx + w, sy + w, 0.0]},
            {"type": "box", "min": [-w, -w, sz], "max": [sx + w, sy + w, sz + w]}]


def fly(seed: int, out: Path, mode: str = "slabs") -> dict:
    cli = [sys.executable, "-m", "ftastar.cli.main"]
    world = out / f"world-{seed}.yaml"
    subprocess.run([*cli, "generate", *GENERATE, "--seed", str(seed), "--out", str(world)], check=True,
                   capture_output=True)
    d = yaml.safe_load(world.read_text())
    if any(float(o) != 0.0 for o in d["world"].get("origin", [0, 0, 0])):
        raise SystemExit("the slabs assume a world origin at 0")
    if mode == "slabs":
        slabs = face_slabs(d["world"]["size"])
        d["world"]["obstacles"] += slabs
        d["truth"]["obstacles"] += slabs
    elif mode == "field":
        d["world"]["boundary_field"] = True
    walled = out / f"walled-{seed}.yaml"
    walled.write_text(yaml.safe_dump(d))
    r = subprocess.run([*cli, "track", str(walled), "--replan", "--planner", "improved-ft-astar", "--json"],
                       capture_output=True, text=True)
    try:
        f = json.loads(r.stdout)
    except json.JSONDecodeError:
        return {"seed": seed, "error": (r.stderr.strip().splitlines() or ["?"])[-1]}
    return {"seed": seed, **{k: f.get(k) for k in ("reached_goal", "collided", "replans", "min_clearance_flown_m",
                                                    "reason")}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("--mode", choices=("slabs", "field", "none"), default="slabs",
                    help="slabs: the faces as 10 m boxes in chart and truth; field: world.boundary_field (D26); "
                         "none: the study's world as it is")
    ap.add_argument("--out", type=Path, default=None, help="keep the generated worlds here (default: a temp dir)")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = a.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        print("| seed | reached goal | collided | replans | min clearance flown (m) | reason |\n|---|---|---|---|---|---|")
        for s in a.seeds:
            r = fly(s, out, a.mode)
            if "error" in r:
                print(f"| {s} | error: {r['error']} | | | | |", flush=True)
                continue
            mc = r["min_clearance_flown_m"]
            print(f"| {s} | {r['reached_goal']} | {r['collided']} | {r['replans']} | "
                  f"{'-' if mc is None else f'{mc:.2f}'} | {r['reason']} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
