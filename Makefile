# aquawalk — every target sets itself up from scratch on a fresh clone.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup setup-browser test test-fast lint typecheck demo bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,video,dask]"
	touch $(STAMP)

# Debian's chromium, for the test that renders the report page (tests/test_report_page.py);
# installed where apt-get is there and we are root, else the test says why it skips
setup-browser:
	@if command -v chromium >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
		|| echo "setup-browser: chromium could not be installed; the report page test will skip"; \
	else echo "setup-browser: no apt-get or not root; the report page test skips without chromium"; fi

lint: setup
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples

typecheck: setup
	$(BIN)/mypy

test: setup setup-browser lint typecheck
	$(BIN)/python -m pytest

# the unit and physics tests without the end-to-end runs (processes, closed loops of many seconds)
test-fast: setup lint typecheck
	$(BIN)/python -m pytest -m "not slow"

demo: setup
	$(BIN)/aquawalk demo --out results/demo

bench: setup
	$(BIN)/python benchmarks/run.py --out benchmarks/results.json

clean:
	rm -rf $(VENV) results .pytest_cache .mypy_cache .ruff_cache
