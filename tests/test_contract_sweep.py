"""Bad input to ``ftastar sweep`` and ``ftastar results`` (issue #12): exit 2, one line naming it, no traceback.

Databases that are not ftastar result stores (a directory, random bytes, a
corrupt header, another program's SQLite schema, pages corrupted in the middle,
a lock held by another writer), scheduler addresses that are malformed or
answer nothing, hostile or binary spec and scenario files, and specs that
multiply out to more runs than a sweep may hold.
"""

from __future__ import annotations

import os
import random
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from contract import assert_contract, run_cli

BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))


def _small_world(d: Path) -> Path:
    p = d / "small.yaml"
    p.write_text(yaml.safe_dump({
        "name": "small", "world": {"size": [40, 30, 20], "resolution": 1.0,
                                   "obstacles": [{"type": "box", "min": [18, 0, 0], "max": [22, 20, 20]}]},
        "start": [5, 10, 10], "goal": [35, 10, 10]}))
    return p


def _spec(d: Path, body: dict | None = None) -> Path:
    _small_world(d)
    p = d / "spec.yaml"
    p.write_text(yaml.safe_dump(body or {"name": "c", "scenarios": [{"file": "small.yaml"}], "planners": ["astar"]}))
    return p


def _valid_store(path: Path, n_rows: int = 0) -> Path:
    from ftastar.experiments.store import ResultStore

    st = ResultStore(path)
    rows = [{"run_key": f"k{i:06d}", "planner": "astar", "status": "found", "params": {},
             "error": "x" * 300, "difficulty": {"n_obstacles": i}} for i in range(n_rows)]
    if rows:
        st.put(None, rows)
    st.close()
    return path


# ------------------------------------------------------------------ databases
def db_directory(d: Path) -> Path:
    p = d / "db.sqlite"
    p.mkdir()
    return p


def db_random_bytes(d: Path) -> Path:
    p = d / "db.sqlite"
    p.write_bytes(random.Random(0).randbytes(16384))
    return p


def db_corrupt_header(d: Path) -> Path:
    p = _valid_store(d / "db.sqlite", 10)
    data = bytearray(p.read_bytes())
    data[:100] = random.Random(1).randbytes(100)
    p.write_bytes(bytes(data))
    return p


def db_foreign_tables(d: Path) -> Path:
    p = d / "db.sqlite"
    con = sqlite3.connect(p)
    con.execute("CREATE TABLE users (id INTEGER PRIMARY KEY, name TEXT)")
    con.execute("INSERT INTO users VALUES (1, 'ada')")
    con.commit()
    con.close()
    return p


def db_foreign_columns(d: Path) -> Path:
    p = d / "db.sqlite"
    con = sqlite3.connect(p)
    con.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)")
    con.execute("INSERT INTO meta VALUES ('schema_version', '1')")
    con.execute("CREATE TABLE runs (run_key TEXT PRIMARY KEY, something_else REAL)")
    con.commit()
    con.close()
    return p


def db_corrupt_middle(d: Path) -> Path:
    """A valid store whose pages in the middle are overwritten (the header and the schema page stay intact)."""
    p = _valid_store(d / "db.sqlite", 2000)
    data = bytearray(p.read_bytes())
    page = 4096
    n_pages = len(data) // page
    assert n_pages > 20
    mid = n_pages // 2
    data[mid * page:(mid + 4) * page] = random.Random(2).randbytes(4 * page)
    p.write_bytes(bytes(data))
    con = sqlite3.connect(p)  # the damage is real: SQLite itself finds it
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] != "ok"
    except sqlite3.DatabaseError:
        pass
    finally:
        con.close()
    return p


BAD_DBS = [db_directory, db_random_bytes, db_corrupt_header, db_foreign_tables, db_foreign_columns, db_corrupt_middle]


@pytest.mark.parametrize("make_db", BAD_DBS, ids=lambda f: f.__name__)
def test_sweep_refuses_a_bad_db(tmp_path, make_db):
    spec = _spec(tmp_path)
    db = make_db(tmp_path)
    before = db.read_bytes() if db.is_file() else None
    proc = run_cli(["sweep", str(spec), "--db", str(db), "--workers", "1", "--quiet"])
    msg = assert_contract(proc, 2, names="--db", out_dir=tmp_path)
    assert str(db) in msg
    if before is not None:
        assert db.read_bytes() == before  # nothing was written into someone else's file


@pytest.mark.parametrize("make_db", BAD_DBS, ids=lambda f: f.__name__)
def test_results_refuses_a_bad_db(tmp_path, make_db):
    db = make_db(tmp_path)
    proc = run_cli(["results", str(db)])
    assert_contract(proc, 2, names=str(db), out_dir=tmp_path)


LOCKER = """
import sqlite3, sys, time
con = sqlite3.connect(sys.argv[1], isolation_level=None)
con.execute("BEGIN IMMEDIATE")
con.execute("INSERT INTO meta VALUES ('held', 'by the test')")
print("locked", flush=True)
time.sleep(120)
"""


@pytest.mark.slow
def test_sweep_refuses_a_db_another_writer_holds(tmp_path):
    spec = _spec(tmp_path)
    db = _valid_store(tmp_path / "db.sqlite", 3)
    holder = subprocess.Popen([sys.executable, "-c", LOCKER, str(db)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        proc = run_cli(["sweep", str(spec), "--db", str(db), "--workers", "1", "--quiet"], timeout=60)
        msg = assert_contract(proc, 2, names="--db", out_dir=tmp_path)
        assert "locked by another process" in msg
        # a reader is not blocked by the writer (WAL): results still works
        proc = run_cli(["results", str(db)], timeout=60)
        assert proc.returncode == 0, proc.stderr.decode()
    finally:
        holder.kill()
        holder.wait(timeout=30)


# ------------------------------------------------------------------ scheduler
@pytest.mark.parametrize("address", ["not a url", "tcp://", "tcp://host", "foo://127.0.0.1:8786",
                                     "tcp://127.0.0.1:70000", "tcp://127.0.0.1:1"])
def test_sweep_refuses_a_bad_scheduler(tmp_path, address):
    spec = _spec(tmp_path)
    proc = run_cli(["sweep", str(spec), "--db", str(tmp_path / "r.sqlite"), "--scheduler", address, "--quiet"],
                   timeout=90)
    assert_contract(proc, 2, names="--scheduler", out_dir=tmp_path)


# ------------------------------------------------------------------ specs
def spec_binary(d: Path) -> tuple[Path, str]:
    p = d / "spec.yaml"
    p.write_bytes(b"name: x\nscenarios: [\xff\xfe\x00\x81]\n")
    return p, str(p)


def spec_alias_bomb(d: Path) -> tuple[Path, str]:
    p = d / "spec.yaml"
    p.write_text(BOMB + "scenarios: [{file: small.yaml}]\nplanners: [{name: astar, params: {heuristic_weight: *i}}]\n")
    return p, "aliases expanded"


def spec_bomb_in_scenario_file(d: Path) -> tuple[Path, str]:
    p = _spec(d, {"scenarios": [{"file": "bomb.yaml"}], "planners": ["astar"]})
    (d / "bomb.yaml").write_text(BOMB + "name: bomb\nworld: {size: [10, 10, 10], obstacles: *i}\n")
    return p, "aliases expanded"


def spec_binary_scenario_file(d: Path) -> tuple[Path, str]:
    p = _spec(d, {"scenarios": [{"file": "bin.yaml"}], "planners": ["astar"]})
    (d / "bin.yaml").write_bytes(b"name: \xc3\x28\n")
    return p, "UTF-8"


def spec_duplicate_key(d: Path) -> tuple[Path, str]:
    p = d / "spec.yaml"
    p.write_text("scenarios: [{file: small.yaml}]\nplanners: [astar]\nplanners: [rrt]\n")
    return p, "duplicate key"


def spec_huge_count(d: Path) -> tuple[Path, str]:
    return _spec(d, {"scenarios": [{"generate": {"obstacles": 3, "count": 100_000_000}}],
                     "planners": ["astar"]}), "100,000,000 runs"


def spec_huge_grid(d: Path) -> tuple[Path, str]:
    return _spec(d, {"scenarios": [{"generate": {"obstacles": [2, 3, 4, 5], "count": 1000}}],
                     "planners": [{"name": "astar", "grid": {"heuristic_weight": [1.0 + i / 1000 for i in range(300)]}}]}
                 ), "1,200,000 runs"


def spec_huge_seeds(d: Path) -> tuple[Path, str]:
    return _spec(d, {"scenarios": [{"generate": {"obstacles": 3, "count": 2000}}],
                     "planners": ["rrt"], "seeds": list(range(1000))}), "2,000,000 runs"


BAD_SPECS = [spec_binary, spec_alias_bomb, spec_bomb_in_scenario_file, spec_binary_scenario_file, spec_duplicate_key,
             spec_huge_count, spec_huge_grid, spec_huge_seeds]


@pytest.mark.parametrize("dry_run", [True, False], ids=["dry-run", "run"])
@pytest.mark.parametrize("make_spec", BAD_SPECS, ids=lambda f: f.__name__)
def test_sweep_refuses_a_bad_spec(tmp_path, make_spec, dry_run):
    spec, needle = make_spec(tmp_path)
    db = tmp_path / "r.sqlite"
    args = ["sweep", str(spec), "--db", str(db), "--workers", "1", "--quiet"] + (["--dry-run"] if dry_run else [])
    proc = run_cli(args, timeout=120)
    msg = assert_contract(proc, 2, names=needle, out_dir=tmp_path)
    if "scenario_file" in make_spec.__name__:
        assert "scenarios[0]" in msg  # which entry of the spec
    assert not db.exists()  # refused before the store was created


def test_the_run_cap_is_checked_without_expanding():
    from ftastar.errors import InputError
    from ftastar.experiments.sweep import MAX_RUNS, check_size, count_runs, spec_from_dict

    spec = spec_from_dict({"scenarios": [{"generate": {"obstacles": [2, 4], "count": 10**12}}, {"bundled": "paper-6"}],
                           "planners": [{"name": "astar", "grid": {"heuristic_weight": [1, 2, 3]}},
                                        {"name": "rrt", "params": {"max_iterations": 100}}],
                           "seeds": [0, 1]})
    assert count_runs(spec) == (2 * 10**12 + 1, 3 + 2)
    with pytest.raises(InputError, match="at most 1,000,000 runs"):
        check_size(spec)
    small = spec_from_dict({"scenarios": [{"generate": {"obstacles": [2, 4], "count": 5}}], "planners": ["astar"]})
    assert check_size(small) == 10 and MAX_RUNS == 1_000_000


def test_a_foreign_sqlite_file_is_left_untouched(tmp_path):
    from ftastar.errors import InputError
    from ftastar.experiments.store import ResultStore

    db = db_foreign_tables(tmp_path)
    with pytest.raises(InputError, match="other tables: users"):
        ResultStore(db, field="--db")
    con = sqlite3.connect(db)
    names = [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")]
    con.close()
    assert names == ["users"]
    assert not Path(str(db) + "-wal").exists() or os.path.getsize(str(db) + "-wal") == 0
