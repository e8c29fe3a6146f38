# Every target sets itself up from nothing: `make demo` and `make test` on a fresh clone just work.
# `make demo` installs qnav alone (numpy, numba, scipy, matplotlib, ...: what the demo runs on);
# every other target installs the extras too (torch, ray, SB3, the peers: about 1.8 GB).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
DEMO_STAMP := $(VENV)/.installed-demo-stamp
EXTRAS := test,bench,distributed,rl,ros

.PHONY: install demo test test-fast lint bench clean clean-cache

$(DEMO_STAMP): pyproject.toml
	@echo "make demo: installing qnav without extras into $(VENV) ('make install' adds $(EXTRAS))"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	touch $(DEMO_STAMP)

$(STAMP): pyproject.toml
	@echo "installing qnav with every extra ($(EXTRAS): torch, ray, SB3, ... about 1.8 GB) into $(VENV)"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[$(EXTRAS)]'
	touch $(STAMP) $(DEMO_STAMP)

# numba's cache filled up front, once, so no later command waits for a compilation (~1-4 min).
# (`make test` compiles into a fresh cache of its own, so it does not need this.)
install: $(STAMP)
	$(VENV)/bin/qnav compile

demo: $(DEMO_STAMP)
	$(VENV)/bin/qnav demo --out demo-out

# Tests run in JOBS worker processes (pytest-xdist), each worker taking a run of tests in file
# order and, when it runs out, taking half of what another has left (worksteal: a slow test late
# in the order does not leave a worker idle); the workers share one numba cache.
# `make test JOBS=0` runs in-process.
JOBS   ?= 2
XDIST  := $(if $(filter 0,$(JOBS)),,-n $(JOBS) --dist worksteal)

# Python's bytecode is written even where PYTHONDONTWRITEBYTECODE is set: without it every test
# worker and every `qnav` subprocess of a test compiles qnav's sources again, and pytest rewrites
# every test file's asserts again on every run (about 10 s a worker). __pycache__ is ignored by git.
PYC := PYTHONDONTWRITEBYTECODE=

# Every test run compiles into a fresh numba cache, removed after (a kept cache can hold code
# compiled from a helper that has since been edited: numba does not notice edits to inlined helpers).
test: $(STAMP)
	$(VENV)/bin/ruff check src tests
	@cache=$$(mktemp -d "$${TMPDIR:-/tmp}/qnav-numba-XXXXXX") && trap 'rm -rf "$$cache"' EXIT && \
	  echo "NUMBA_CACHE_DIR=$$cache $(PY) -m pytest -q $(XDIST)" && \
	  $(PYC) NUMBA_CACHE_DIR="$$cache" $(PY) -m pytest -q $(XDIST)

# The inner loop: everything but the tests marked @pytest.mark.slow (the demo, suites, Ray).
# Its numba cache is kept, one per state of the sources (a digest of every file under src/qnav):
# the next run of the same code compiles nothing, and any edit starts a fresh cache, so no
# compiled copy of an edited helper is ever reused. Caches of earlier sources are removed.
NUMBA_KEPT := $(abspath $(VENV))/numba-cache
test-fast: $(STAMP)
	@key=$$(find src/qnav -type f \( -name '*.py' -o -name '*.npz' \) | LC_ALL=C sort | xargs sha1sum | sha1sum | cut -c1-12) && \
	  mkdir -p $(NUMBA_KEPT) && find $(NUMBA_KEPT) -mindepth 1 -maxdepth 1 ! -name "$$key" -exec rm -rf {} + && \
	  echo "NUMBA_CACHE_DIR=$(NUMBA_KEPT)/$$key $(PY) -m pytest -q -m 'not slow' $(XDIST)" && \
	  $(PYC) NUMBA_CACHE_DIR="$(NUMBA_KEPT)/$$key" $(PY) -m pytest -q -m "not slow" $(XDIST)

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests

bench: $(STAMP)
	$(VENV)/bin/qnav bench astar

clean: clean-cache
	rm -rf $(VENV) demo-out build *.egg-info src/*.egg-info .pytest_cache .hypothesis

# numba's caches of compiled code (stale after an edit to a helper it inlined from another file)
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
