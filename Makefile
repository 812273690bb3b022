# Two commands for a fresh machine with Python 3.11: `make demo` and `make test`.
# Each creates .venv on first use (and again when pyproject.toml changes).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all lint bench up clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/imitate demo

test: $(STAMP)
	$(PY) -m pytest -q

# Also the tests marked slow or fetched; the fetched ones need `imitate data fetch dollar1_unistroke`.
test-all: $(STAMP)
	$(PY) -m pytest -q --slow

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(VENV)/bin/imitate bench --json

up: $(STAMP)
	$(VENV)/bin/imitate up

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
