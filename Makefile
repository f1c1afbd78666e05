# Two entry points that work on a fresh machine:
#   make verify   set up the virtual environment and run the main job on the reference case
#   make test     set up the virtual environment and run the test suite (the CI subset)
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
CASE   ?= cases/seed_m03_z170.toml

.PHONY: setup verify test test-all bench clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

verify: setup
	$(VENV)/bin/swg gap $(CASE)

test: setup
	$(PY) -m pytest -q -m "not slow"

test-all: setup
	$(PY) -m pytest -q

bench: setup
	for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) results/*/ results/.cache
