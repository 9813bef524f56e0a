# Two commands on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast install bench clean browser lint docs

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	@# bytecode for the editable sources now: where PYTHONDONTWRITEBYTECODE is set, every process
	@# would otherwise compile ~90 modules from source (~0.25 s of each cold start)
	$(BIN)/python -m compileall -q src
	touch $(STAMP)

install: $(STAMP)

# every demo output goes under DEMO_OUT (`make demo DEMO_OUT=/tmp/demo`), printed at the end
DEMO_OUT ?= out/demo
demo: $(STAMP)
	$(BIN)/ftastar plan paper-6 --planner improved-ft-astar --out $(DEMO_OUT)
	$(BIN)/ftastar track paper-6 --planner improved-ft-astar --planner astar --out $(DEMO_OUT)
	$(BIN)/ftastar compare paper-6 --seeds 2 --out $(DEMO_OUT)/compare
	@echo "demo outputs written to $(abspath $(DEMO_OUT)) (result.json, scene.png, track.json, tracking plots, compare/)"

# everything: lint (ruff + mypy), the API docs check, the whole suite (slow tests included)
test: $(STAMP) browser lint docs
	$(BIN)/python -m pytest -q

# the inner loop: no lint, no slow tests, both cores
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" -x -n 2

# Debian's chromium for the HTML-report browser tests (they skip, saying why, where it cannot be had)
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  { (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null 2>&1 \
	    || echo "note: could not install chromium; browser tests will be skipped"; }

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_astar.py

clean:
	rm -rf $(VENV) out .pytest_cache

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples scripts
	$(BIN)/mypy

# docs/api.md must be what the docstrings generate; the HTML API goes to out/docs/
docs: $(STAMP)
	$(BIN)/python scripts/gen_api_docs.py --check
	$(BIN)/pdoc -d numpy -o out/docs ftastar
