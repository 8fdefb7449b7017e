# Two commands do everything: `make test` and `make demo`. Each creates .venv when missing and (re)installs the
# package with its dev extras when pyproject.toml is newer than the last install.
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= results
JOBS ?= 2

.PHONY: test test-jit demo bench arms docs tutorial lint install clean

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --upgrade --quiet pip
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

install: $(STAMP)

# The suite on $(JOBS) worker processes (pytest-xdist), one test file per worker so that a file's module fixtures
# (the paper's reproduction) run once.
test: $(STAMP)
	$(VENV)/bin/lint-imports --no-cache
	$(PY) -m pytest -q -n $(JOBS) --dist loadfile

# The compiled batch's tests (simulate_batch(..., jit=True)): numba is not in the dev extra, because its cold compile
# of the batch's loops and of each arm's functions (some 3 min of CPU, cached after) would double the suite's time;
# `make test` skips these, this target installs the batch-jit extra and runs them.
test-jit: $(STAMP)
	$(PY) -m pip install --quiet -e ".[dev,batch-jit]"
	$(PY) -m pytest -q -n $(JOBS) --dist loadfile tests/test_batch_compiled.py tests/test_batch_lanes.py \
		tests/test_batch_speedups.py tests/test_robustness_any_arm.py

demo: $(STAMP)
	$(PY) -m underactuated_os reproduce --out $(OUT)

bench: $(STAMP)
	$(PY) -m pytest benchmarks -o addopts="" --benchmark-only -q -p no:cacheprovider

# The acceptance table: every arm with each revolute joint passive in turn, on `uos simulate`'s defaults.
arms: $(STAMP)
	$(PY) -m underactuated_os arms --all --jobs $(JOBS) --out docs/arms.md

# The documentation: the pages in docs/ and the API reference from the docstrings (mkdocs + mkdocstrings), offline,
# warnings as errors, into site/.
docs: $(STAMP)
	$(VENV)/bin/mkdocs build --strict --site-dir site

# The tutorial (docs/tutorial.py, a jupytext script) as a notebook, executed by nbmake.
tutorial: $(STAMP)
	mkdir -p build/tutorial
	$(VENV)/bin/jupytext --to ipynb --output build/tutorial/tutorial.ipynb docs/tutorial.py
	cd build/tutorial && ../../$(PY) -m pytest --nbmake -p no:cacheprovider -o addopts="" tutorial.ipynb

lint: $(STAMP)
	$(PY) -m ruff check underactuated_os tests benchmarks examples
	$(VENV)/bin/lint-imports --no-cache

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .benchmarks *.egg-info site build
