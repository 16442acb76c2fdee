PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test test-pythons test-fast lint typecheck format bench train clean browser

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

# mypy finds the tracklens package through a link, since this folder is the package itself
MYPY_ROOT := $(VENV)/mypy
TYPED := tracklens.pipelines tracklens.drivers tracklens.blueprints tracklens.app

$(MYPY_ROOT)/tracklens: $(STAMP)
	mkdir -p $(MYPY_ROOT)
	ln -sfn ../.. $@

run: $(STAMP)
	$(BIN)/tracklens run --save tracklens.rrd

# tests/test_web_viewer.py opens the served web viewer in Debian's Chromium. Where it is missing
# and this runs as root with apt (CI), it is installed; anywhere else that one test skips, saying so.
CHROMIUM := /usr/bin/chromium

browser:
	@if [ ! -x $(CHROMIUM) ] && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "browser: installing Debian's chromium for tests/test_web_viewer.py"; \
	  apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1 \
	    || { apt-get update -q >/dev/null 2>&1 \
	         && apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1; } \
	    || echo "browser: could not install chromium: tests/test_web_viewer.py will skip"; \
	fi

# The tests held to the wall clock (marked realtime: deadlines, live pacing, processes that meet)
# run after the rest have run on every core, two files at a time: one at a time they kept about
# one core of two busy, and two at a time they keep their deadlines on 2 cores (a test file stays
# on one worker).
REALTIME_WORKERS := 2

test: $(STAMP) typecheck browser
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m "not realtime"
	$(BIN)/python -m pytest -q -m realtime -n $(REALTIME_WORKERS) --dist loadfile
	$(MAKE) --no-print-directory test-pythons

# The suite's fast part (not slow, not realtime) on the other supported Pythons, each in its own
# .venv-3.X, where pyenv or PATH has that Python (a missing one is skipped, and said).
OTHER_PYTHONS := 3.10 3.12 3.13

test-pythons: $(STAMP)
	@$(BIN)/python -c "import sys; \
	  toml = __import__('tomllib' if sys.version_info >= (3, 11) else 'tomli'); \
	  p = toml.load(open('pyproject.toml', 'rb'))['project']; \
	  print(*p['dependencies'], *p['optional-dependencies']['dev'], sep='\n')" > $(VENV)/requirements-others.txt
	@$(MAKE) --no-print-directory -j3 $(OTHER_PYTHONS:%=venv-deps-%)
	@for v in $(OTHER_PYTHONS); do \
	  venv=.venv-$$v; \
	  if [ ! -f $$venv/.deps ]; then echo "test-pythons: no Python $$v here: skipped"; continue; fi; \
	  if [ ! $$venv/.installed -nt $$venv/.deps ]; then \
	    $$venv/bin/pip install --quiet --no-deps -e . && touch $$venv/.installed || exit 1; \
	  fi; \
	  echo "test-pythons: Python $$v ($$(readlink -f $$venv/bin/python))"; \
	  $$venv/bin/python -m pytest -q -p no:cacheprovider -m "not slow and not realtime" \
	    -n auto --dist loadfile || exit 1; \
	done

# One other Python's .venv-3.X with the project's dependencies (constraints.txt's versions),
# remade where pyproject.toml or constraints.txt changed; nothing where that Python is not here.
# test-pythons makes them side by side (their downloads overlap), then installs the project
# itself into each in turn: setuptools writes tracklens.egg-info into this folder.
venv-deps-%:
	@py=$$(ls -d $$HOME/.pyenv/versions/$*.*/bin/python 2>/dev/null | tail -n 1); \
	[ -n "$$py" ] || py=$$(command -v python$* || true); \
	venv=.venv-$*; \
	if [ -z "$$py" ]; then rm -f $$venv/.deps; exit 0; fi; \
	if [ ! $$venv/.deps -nt pyproject.toml ] || [ ! $$venv/.deps -nt constraints.txt ]; then \
	  rm -f $$venv/.deps; \
	  $$py -m venv $$venv && $$venv/bin/pip install --quiet --upgrade pip \
	    && $$venv/bin/pip install --quiet -c constraints.txt -r $(VENV)/requirements-others.txt \
	    && touch $$venv/.deps; \
	fi

# the quick loop while working: lint, types and the tests not marked slow (under a minute), the
# ones held to the wall clock after the rest
test-fast: $(STAMP) typecheck
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m "not slow and not realtime"
	$(BIN)/python -m pytest -q -m "not slow and realtime" -n $(REALTIME_WORKERS) --dist loadfile

# The learned ball scorer from ../shared/data (CPU, about 25 minutes on 2 cores): writes
# pipelines/ball/acd/ballness.onnx and .json. CI never trains.
train: $(STAMP)
	$(BIN)/pip install --quiet -c constraints.txt -e '.[train]'
	$(BIN)/tracklens train

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(MYPY_ROOT)/tracklens
	$(BIN)/mypy $(addprefix -p ,$(TYPED))

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/tracklens bench
	$(BIN)/python -m bench.bench_ball
	$(BIN)/python -m bench.bench_detect
	$(BIN)/python -m bench.real_detect
	$(BIN)/python -m bench.bench_sim
	$(BIN)/python -m bench.bench_logging
	$(BIN)/python -m bench.bench_video
	$(BIN)/python -m bench.table1_range
	$(BIN)/python -m bench.dim_light
	$(BIN)/python -m bench.bench_follow
	$(BIN)/python -m bench.bench_sim_indoor
	$(BIN)/python -m bench.imm_vs_cv
	$(BIN)/python -m bench.bench_serial
	$(BIN)/python -m bench.zenoh_latency
	$(BIN)/python -m bench.lens_ranges
	$(BIN)/python -m bench.team

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .ruff_cache
