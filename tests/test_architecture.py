"""The habits that keep the house in shape: no import cycles, small files with one named concern, public docs."""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "ftastar"

#: compiled kernels may be longer than the 600-line rule (one numba kernel per file reads best whole)
LONG_FILES_ALLOWED: dict[str, str] = {}
MAX_LINES = 600


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(SRC).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imports(mod: str, path: Path, known: set[str]) -> set[str]:
    """Every ftastar module ``mod`` imports, at module level or inside functions."""
    tree = ast.parse(path.read_text())
    is_pkg = path.name == "__init__.py"
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                root = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                prefix = ".".join(root + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            names = [f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in known else prefix for a in node.names]
        else:
            continue
        for n in names:
            while n and n not in known:
                n = n.rpartition(".")[0]
            if n and n != mod and not mod.startswith(n + "."):  # importing one's own package runs first anyway
                out.add(n)
    return out


def test_no_import_cycles():
    mods = _modules()
    known = set(mods)
    graph = {m: _imports(m, p, known) for m, p in mods.items()}
    # Tarjan's strongly connected components
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_files_are_small_and_name_their_concern():
    long, unnamed = [], []
    for p in _modules().values():
        n = len(p.read_text().splitlines())
        rel = str(p.relative_to(SRC))
        if n > MAX_LINES and rel not in LONG_FILES_ALLOWED:
            long.append(f"{rel}: {n} lines")
        doc = ast.get_docstring(ast.parse(p.read_text()))
        if n > 5 and not (doc and doc.strip().splitlines()[0].strip()):
            unnamed.append(rel)
    assert not long, "files over ~600 lines: " + ", ".join(long)
    assert not unnamed, "modules without a first docstring line naming their concern: " + ", ".join(unnamed)


def test_no_private_names_used_across_modules():
    """``from x import _name`` between ftastar modules reaches into another module's internals."""
    bad = []
    for mod, p in _modules().items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("ftastar")):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        bad.append(f"{mod}: from {'.' * node.level}{node.module or ''} import {a.name}")
    assert not bad, "private names imported across modules:\n" + "\n".join(bad)


@pytest.mark.parametrize("name", importlib.import_module("ftastar").__all__)
def test_public_names_are_documented(name):
    import ftastar

    obj = getattr(ftastar, name)
    if name == "__version__":
        assert isinstance(obj, str)
        return
    doc = inspect.getdoc(obj)
    assert doc and len(doc) > 20, f"ftastar.{name} has no docstring"
    if inspect.isfunction(obj) and inspect.signature(obj).parameters:
        assert "Parameters" in doc or "----" in doc or len(inspect.signature(obj).parameters) <= 2, \
            f"ftastar.{name}: numpydoc Parameters section missing"
