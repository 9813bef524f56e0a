# Two commands on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install bench clean browser lint

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/ftastar plan paper-6 --planner improved-ft-astar --out out/demo
	$(BIN)/ftastar track paper-6 --planner improved-ft-astar --planner astar --out out/demo
	$(BIN)/ftastar compare paper-6 --seeds 2 --out out/demo/compare
	@echo "demo outputs written to $(CURDIR)/out/demo (result.json, scene.png, track.json, tracking plots, compare/)"

test: $(STAMP) browser
	$(BIN)/python -m pytest -q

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
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/mypy
