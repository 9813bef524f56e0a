"""Write docs/api.md, the public Python API, from the docstrings (pdoc's documentation model).

Usage: ``python scripts/gen_api_docs.py`` (write) or ``--check`` (exit 1 when docs/api.md is stale,
as ``make docs`` does in CI).  The HTML version is ``pdoc -o out/docs ftastar``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

import pdoc.doc as pd

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "api.md"

#: the modules whose public members make the documented API, in reading order
MODULES = (
    "ftastar.api",
    "ftastar.pipeline",
    "ftastar.planners.base",
    "ftastar.planners.registry",
    "ftastar.planners.params",
    "ftastar.fields.safety",
    "ftastar.errors",
)


def _members(mod: pd.Module) -> list[pd.Doc]:
    names = getattr(mod.obj, "__all__", None)
    out = []
    for name, m in mod.members.items():
        if name.startswith("_") or (names is not None and name not in names):
            continue
        if isinstance(m, (pd.Function, pd.Class)) and m.modulename == mod.modulename:
            out.append(m)
    return out


def _block(m: pd.Doc, level: int) -> list[str]:
    lines = [f"{'#' * level} `{m.name}`", ""]
    if isinstance(m, pd.Function):
        lines += ["```python", f"def {m.name}{m.signature}", "```", ""]
    elif isinstance(m, pd.Class):
        lines += ["```python", f"class {m.name}", "```", ""]
    doc = (m.docstring or "").strip()
    lines += [doc or "(no docstring)", ""]
    if isinstance(m, pd.Class):
        for sub in m.own_members:
            if sub.name.startswith("_") or not isinstance(sub, (pd.Function, pd.Variable)):
                continue
            if isinstance(sub, pd.Variable) and not sub.docstring:
                continue
            head = f"{sub.name}{sub.signature}" if isinstance(sub, pd.Function) else sub.name
            first = (sub.docstring or "").strip().splitlines()
            lines.append(f"- `{head}` — {first[0] if first else ''}")
        lines.append("")
    return lines


def render() -> str:
    top = importlib.import_module("ftastar")
    lines = ["# Python API", "",
             "Generated from the docstrings by `scripts/gen_api_docs.py` (pdoc's model); do not edit by hand.",
             "`make docs` checks it is current and builds the HTML version into `out/docs/`.", "",
             "## `import ftastar`", "", (top.__doc__ or "").strip(), "",
             "Exported names: " + ", ".join(f"`{n}`" for n in top.__all__), ""]
    for name in MODULES:
        mod = pd.Module(importlib.import_module(name))
        lines += [f"## `{name}`", "", (mod.docstring or "").strip(), ""]
        for m in _members(mod):
            lines += _block(m, 3)
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if docs/api.md is not what the code generates")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        if not OUT.exists() or OUT.read_text() != text:
            print(f"{OUT.relative_to(ROOT)} is stale: run python scripts/gen_api_docs.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text)
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
