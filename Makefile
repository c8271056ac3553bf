PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench reproduce clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

# the demo needs only the package itself (no test extras); `make test` adds them to the same venv
DEMO_STAMP := $(VENV)/.installed-demo

$(DEMO_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e .
	touch $(DEMO_STAMP)

demo: $(DEMO_STAMP)
	$(BIN)/swarmtopo run arena -o out/demo
	$(BIN)/swarmtopo report out/demo

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks scripts fuzz
	$(BIN)/mypy

test: lint
	$(BIN)/python -m pytest -q

# Fuzz every input parser (fuzz/fuzz_*.py, atheris from the fuzz extra) for FUZZ_SECONDS each.
FUZZ_SECONDS ?= 600
FUZZ_STAMP := $(VENV)/.installed-fuzz
.PHONY: fuzz

$(FUZZ_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e '.[test,fuzz]'
	touch $(FUZZ_STAMP)

fuzz: $(FUZZ_STAMP)
	for target in fuzz/fuzz_*.py; do FUZZ_SECONDS=$(FUZZ_SECONDS) $(BIN)/python $$target || exit 1; done

# The benchmarks time the library against the slow references kept in tests/_reference.
bench: $(STAMP)
	$(BIN)/python benchmarks/bench_simulate.py
	PYTHONPATH=tests $(BIN)/python benchmarks/bench_pipeline.py
	PYTHONPATH=tests $(BIN)/python benchmarks/bench_gvd.py
	$(BIN)/python benchmarks/bench_edt.py
	PYTHONPATH=tests $(BIN)/python benchmarks/bench_confidence.py --threads 2
	$(BIN)/python benchmarks/bench_incremental.py
	$(BIN)/python benchmarks/bench_server.py --minutes 0.5
	$(BIN)/python benchmarks/bench_dask.py
	PYTHONPATH=tests $(BIN)/python benchmarks/bench_csv.py
	PYTHONPATH=tests $(BIN)/python benchmarks/bench_occupancy.py
	$(BIN)/python benchmarks/bench_export.py
	$(BIN)/python benchmarks/bench_figures.py

# The README's results, on held-out seeds (development used seeds 0-99); about 30 minutes on 2 cores.
reproduce: $(STAMP)
	$(BIN)/python scripts/reproduction_table.py --seeds 1000:1025
	$(BIN)/python scripts/reproduce.py --seeds 1000:1005 --readme README.md
	$(BIN)/python scripts/regimes.py --seeds 12000:12200 -o out/regimes

clean:
	rm -rf out .pytest_cache
