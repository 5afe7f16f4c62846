# Two commands for a fresh machine with only Python: `make demo` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
API_MODULES := $(addprefix adaptflight.,lti signals vehicle plants laws controllers sim analysis scenarios campaigns codegen io report validate rigid_body quaternion)

.PHONY: demo test bench lint docs clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	ADAPTFLIGHT_PROGRESS=1 $(BIN)/adaptflight reproduce --quick --out report

# Test files run on up to 4 worker processes (pytest-xdist), a whole file per worker so its
# module fixtures are computed once; `pytest` alone runs serially.
test: $(STAMP)
	$(BIN)/python -m pytest -n auto --maxprocesses 4 --dist loadfile

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,bench]'
	$(BIN)/python -m benchmarks.run

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples scripts
	$(BIN)/ruff format --check src tests benchmarks examples scripts
	$(BIN)/lint-imports
	$(BIN)/python scripts/structure.py

docs: $(STAMP)
	$(BIN)/pdoc $(API_MODULES) -o docs/api --docformat numpy

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache
