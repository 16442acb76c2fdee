PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint format bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/tracklens run --save tracklens.rrd

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/tracklens bench
	$(BIN)/python -m bench.bench_ball
	$(BIN)/python -m bench.bench_detect
	$(BIN)/python -m bench.bench_sim
	$(BIN)/python -m bench.bench_logging
	$(BIN)/python -m bench.bench_video
	$(BIN)/python -m bench.table1_range
	$(BIN)/python -m bench.bench_follow
	$(BIN)/python -m bench.bench_sim_indoor
	$(BIN)/python -m bench.imm_vs_cv
	$(BIN)/python -m bench.bench_serial
	$(BIN)/python -m bench.zenoh_latency
	$(BIN)/python -m bench.lens_ranges
	$(BIN)/python -m bench.team

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .ruff_cache
