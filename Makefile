# Set-up is part of every target: a fresh clone needs only `make report` or `make test`.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
WHEELS := $(wildcard /opt/wheels)

.PHONY: report test test-all bench mutate clean-venv

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet $(if $(WHEELS),--find-links $(WHEELS)) -e '.[test]'
	touch $(STAMP)

report: $(STAMP)
	$(VENV)/bin/workbench report

# one xdist worker per core; the Dask tests share one worker (--dist loadgroup, xdist_group("dask"));
# the 15 slowest tests are listed at the end, so that a slow newcomer shows in every CI log
PYTEST_ARGS ?= -n auto --dist loadgroup --durations=15

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q $(PYTEST_ARGS)

test-all: $(STAMP)
	$(VENV)/bin/python -m pytest -q -m '' $(PYTEST_ARGS)

bench: $(STAMP)
	$(VENV)/bin/workbench bench all

# soundness mutants of the certifier, each on a temporary copy (not in CI; ~10-20 min on 2 cores)
mutate: $(STAMP)
	$(VENV)/bin/python tools/mutate.py

clean-venv:
	rm -rf $(VENV)
