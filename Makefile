# jamsweep: `make demo` (set up, run and reduce the small default campaign) and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
# the demo needs the package and its plotting extra; the tests need the test tools too
DEMO_STAMP := $(VENV)/.installed-demo
STAMP := $(VENV)/.installed-dev
DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test docs test-slow stress bench lint clean clean-cache

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(DEMO_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[plot]'
	touch $(DEMO_STAMP)

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP) $(DEMO_STAMP)

demo: $(DEMO_STAMP)
	$(BIN)/jamsweep plan configs/demo.yaml
	$(BIN)/jamsweep run configs/demo.yaml
	$(BIN)/jamsweep reduce results/demo --figures

test: $(STAMP)
	$(BIN)/python -m pytest -m "not slow and not stress"

# the site, into site/: strict, so a broken link, an anchor, a page left out of the nav or an API
# name that does not resolve is an error (mkdocs.yml). Builds offline.
$(DOCS_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow  # hybrid vs long damped runs near phi_c, the whole demo: ~4 min

stress: $(STAMP)
	$(BIN)/python -m pytest -m stress tests/stress  # wide fuzzing, dt sweep, long undamped runs, N = 131072

bench: $(STAMP)
	$(BIN)/python benchmarks/kernel.py

lint: $(STAMP)
	$(BIN)/ruff check jamsweep tests benchmarks

# numba's compiled kernels (never stale: any edit under jamsweep/sim/kernel/ recompiles them all,
# see jamsweep/sim/kernel/cache.py); this only frees the disk space.
clean-cache:
	find jamsweep -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) results site .pytest_cache jamsweep.egg-info
