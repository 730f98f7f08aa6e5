# camber: two commands on a fresh machine (Python 3.11+, a C compiler and make):
#   make demo   - create .venv, install camber with its studies extra (Dask, pandas, xarray: the demo's study runs on
#                 a local Dask cluster), run the main job (writes camber-demo/report.md)
#   make test   - create .venv, install camber with its test extra (pytest, pytest-xdist, hypothesis, scipy, cmake),
#                 run the test suite; no test skips itself (CAMBER_ALLOW_SKIPS=1 to allow skips)
#   make test-ci - the same with CI=true: Hypothesis derandomised (the same examples every run)
#   make bench  - the speed benchmarks (benchmarks/bench_*.py), each against its baseline (installs the bench extra)
#   make notebooks - execute notebooks/*.ipynb and store them with their outputs and figures
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: demo test test-ci bench notebooks clean

$(BIN)/python:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "camber needs Python 3.11 or newer, found " + sys.version.split()[0])'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	@touch $@

$(VENV)/.installed-studies: $(VENV)/.installed pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[studies]'
	@touch $@

$(VENV)/.installed-test: $(VENV)/.installed pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $@

demo: $(VENV)/.installed-studies
	$(BIN)/camber demo --out camber-demo --force

# the suite runs on every core (pytest-xdist; one file per worker keeps module fixtures shared)
PYTEST := $(BIN)/python -m pytest -n auto --dist loadfile

test: $(VENV)/.installed-test
	PATH="$(abspath $(BIN)):$$PATH" $(PYTEST)

test-ci: $(VENV)/.installed-test
	CI=true PATH="$(abspath $(BIN)):$$PATH" $(PYTEST)

$(VENV)/.installed-bench: $(VENV)/.installed-test pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	@touch $@

bench: $(VENV)/.installed-bench
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

notebooks: $(VENV)/.installed-test
	$(BIN)/python notebooks/execute.py

clean:
	rm -rf $(VENV) camber-demo .pytest_cache
