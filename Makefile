# mjcost — the two commands of the README are the contract:
#   make demo   runs the whole method on generated data and writes its report, videos and plots
#   make test   installs the project with its test extras and runs the test suite
#   make lint   ruff (lint and format) and mypy (--check-untyped-defs, see pyproject.toml)
#   make docs   the documentation site into site/ (MkDocs, --strict: a broken link or reference fails)
# All create .venv when it is missing and install what they need (system GL libraries too).

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.mjcost-installed
OUT    ?= demo_out
export MUJOCO_GL ?= egl

.PHONY: demo test lint format bench docs docs-serve sysdeps clean

demo: $(STAMP)
	$(BIN)/mjcost demo --out $(OUT)

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy irl mjcost

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve

bench: $(STAMP)
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	@$(MAKE) --no-print-directory sysdeps
	$(BIN)/python -m pip install -q -e ".[dev]"
	@touch $@

# Off-screen rendering needs an EGL (or OSMesa) OpenGL library. Install Debian's when it is
# missing and we may; otherwise say what to install. Nothing else outside .venv is touched.
sysdeps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    echo "installing EGL/Mesa for off-screen rendering (apt-get)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libgl1-mesa-dri libosmesa6 >/dev/null; \
	  else \
	    echo "warning: libEGL.so.1 not found; rendering needs it: sudo apt-get install libegl1 libgl1-mesa-dri"; \
	  fi; \
	fi

clean:
	rm -rf $(VENV) $(OUT) site build *.egg-info .pytest_cache .ruff_cache
