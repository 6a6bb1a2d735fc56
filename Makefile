# aquawalk — every target sets itself up from scratch on a fresh clone.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# numba's kernels compiled into the user's cache (aquawalk compile) for the sources as they are
COMPILED := $(VENV)/.compiled
SOURCES := $(shell find src/aquawalk -name '*.py')

.PHONY: setup setup-browser test test-fast lint typecheck demo bench docs numbers screenshot clean

setup: $(STAMP) $(COMPILED)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,video,dask]"
	touch $(STAMP)

# the first run's compile done here, once per change of the sources: later runs load the cache
$(COMPILED): $(STAMP) $(SOURCES)
	$(BIN)/aquawalk compile
	touch $(COMPILED)

# Debian's chromium, for the test that renders the report page (tests/test_report_page.py);
# installed where apt-get is there and we are root, else the test says why it skips
setup-browser:
	@if command -v chromium >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
		|| echo "setup-browser: chromium could not be installed; the report page test will skip"; \
	else echo "setup-browser: no apt-get or not root; the report page test skips without chromium"; fi

lint: setup
	$(BIN)/ruff check src tests benchmarks examples tools
	$(BIN)/ruff format --check src tests benchmarks examples tools

typecheck: setup
	$(BIN)/mypy

test: setup setup-browser lint typecheck
	$(BIN)/python -m pytest

# the unit and physics tests without the end-to-end runs (processes, closed loops of many seconds)
test-fast: setup lint typecheck
	$(BIN)/python -m pytest -m "not slow"

# the demo; its summary kept as docs/demo-summary.json, whose numbers the README and docs quote
demo: setup
	$(BIN)/aquawalk demo --out results/demo --overwrite
	cp results/demo/summary.json docs/demo-summary.json
	$(BIN)/python tools/render_numbers.py

# the benchmarks; docs/benchmarks.md and the README's speed numbers rewritten from the results
bench: setup
	$(BIN)/python benchmarks/run.py --out benchmarks/results.json
	$(BIN)/python tools/render_numbers.py

# rewrite the marked number blocks of README.md and docs/*.md from the two files above
numbers: setup
	$(BIN)/python tools/render_numbers.py

# the API reference from the docstrings (pdoc): build/api/index.html
docs: setup
	$(BIN)/python tools/apidocs.py --out build/api

# docs/demo-page.png: the demo page's title and summary (results/demo/index.html, from make demo) in headless chromium
screenshot:
	chromium --headless --no-sandbox --hide-scrollbars --screenshot=docs/demo-page.png \
		--window-size=1600,1420 "file://$(CURDIR)/results/demo/index.html"
	$(BIN)/python -c "from PIL import Image; Image.open('docs/demo-page.png').quantize(256).save('docs/demo-page.png', optimize=True)"

clean:
	rm -rf $(VENV) results build .pytest_cache .mypy_cache .ruff_cache
