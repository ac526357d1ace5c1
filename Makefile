# Set-up is part of every target: a fresh clone needs only `make report` or `make test`.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
WHEELS := $(wildcard /opt/wheels)

.PHONY: report test test-all bench clean-venv

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet $(if $(WHEELS),--find-links $(WHEELS)) -e '.[test]'
	touch $(STAMP)

report: $(STAMP)
	$(VENV)/bin/workbench report

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q

test-all: $(STAMP)
	$(VENV)/bin/python -m pytest -q -m ''

bench: $(STAMP)
	$(VENV)/bin/workbench bench all

clean-venv:
	rm -rf $(VENV)
