"""Print the short real examples of docs/exports.md: plan a small scenario with a datum, export every format.

Run from the repository root: ``python scripts/export_snippets.py`` (needs ftastar importable).
Each snippet is the head of a file ``ftastar plan --export`` wrote, cut where marked ``...``.
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
from pathlib import Path

import yaml

SCENARIO = {
    "name": "harbour-demo",
    "world": {"size": [60, 40, 20], "resolution": 1.0,
              "obstacles": [{"type": "sphere", "center": [30, 20, 10], "radius": 6}]},
    "start": [5, 5, 10], "goal": [55, 35, 12],
    "datum": {"lat": 43.295, "lon": 5.365},
    "planner": {"name": "astar"},
}
EXTS = (".csv", ".geojson", ".kml", ".gpx", ".plan", ".bhv", ".yaml")


def _json(obj) -> str:
    """Indented JSON with the innermost lists on one line."""
    text = json.dumps(obj, indent=1)
    return re.sub(r"\[\s+([^\[\]{}]*?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)


def _cut_lines(text: str, n: int) -> str:
    lines = text.splitlines()
    return "\n".join(lines[:n] + (["..."] if len(lines) > n else []))


def main() -> int:
    from ftastar.cli.main import main as cli

    with tempfile.TemporaryDirectory() as d:
        sc = Path(d) / "harbour-demo.yaml"
        sc.write_text(yaml.safe_dump(SCENARIO, sort_keys=False))
        args = ["plan", str(sc), "--quiet"]
        for e in EXTS:
            args += ["--export", str(Path(d) / f"path{e}")]
        code = cli(args)
        if code != 0:
            return code
        out = {e: (Path(d) / f"path{e}").read_text() for e in EXTS}
    print("## scenario\n" + yaml.safe_dump(SCENARIO, sort_keys=False, default_flow_style=None))
    print("## .csv\n" + _cut_lines(out[".csv"], 4))
    g = json.loads(out[".geojson"])
    line = next(f for f in g["features"] if f["geometry"]["type"] == "LineString")
    for k in ("coordinates",):
        line["geometry"][k] = [*line["geometry"][k][:2], "..."]
    for k in ("depth_m", "t_s", "speed_m_s"):
        line["properties"][k] = [*line["properties"][k][:2], "..."]
    pts = [f for f in g["features"] if f["geometry"]["type"] == "Point"]
    g["features"] = [line, pts[0], "..."]
    print("## .geojson (shortened)\n" + _json(g))
    kml = out[".kml"].split("\n")
    for i, ln in enumerate(kml):
        if "<coordinates>" in ln and len(ln) > 120:
            kml[i] = ln[:ln.index("<coordinates>") + 13 + 88] + " ...</coordinates>"
    print("## .kml\n" + _cut_lines("\n".join(kml), 30))
    print("## .gpx\n" + _cut_lines(out[".gpx"], 22))
    q = json.loads(out[".plan"])
    q["mission"]["items"] = [*q["mission"]["items"][:2], "..."]
    print("## .plan (shortened)\n" + _json(q))
    bhv = []
    for ln in out[".bhv"].splitlines():
        if ln.strip().startswith("points"):
            head, _, pts_s = ln.partition("= ")
            ln = head + "= " + ":".join(pts_s.split(":")[:4]) + ":..."
        bhv.append(ln)
    print("## .bhv\n" + "\n".join(bhv))
    print("## .yaml\n" + _cut_lines(out[".yaml"], 17))
    return 0


if __name__ == "__main__":
    sys.exit(main())
