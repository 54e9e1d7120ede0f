# `make run` and `make test` each create .venv on first use (DESIGN §9).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
SYSTEM ?= systems/synthant.yaml
TRACE  ?= traces/$(basename $(notdir $(SYSTEM))).h5

SEEDS       ?= 1:41
EXPERIMENTS ?= a b c
WORKERS     ?= 2

.PHONY: run test test-slow fuzz lint bench reproduce clean

$(BIN)/neurosim: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,plot,sweep,compiled,view,nwb,xarray]'
	@touch $@

run: $(BIN)/neurosim
	$(BIN)/neurosim run $(SYSTEM) -o $(TRACE)
	$(BIN)/neurosim inspect $(TRACE)

test: $(BIN)/neurosim
	$(BIN)/python -m neurosim.compiled.warm systems/synthant.yaml systems/examples/delay_line.yaml
	$(BIN)/python -m pytest -n 2 -p no:cacheprovider

test-slow: $(BIN)/neurosim
	$(BIN)/python -m pytest -m slow

# the fuzzers of tests/test_fuzz.py with a long budget (make test runs a few hundred cases);
# -rP prints how many cases each tried
FUZZ_EXAMPLES ?= 10000
fuzz: $(BIN)/neurosim
	$(BIN)/python -m neurosim.compiled.warm systems/synthant.yaml systems/examples/delay_line.yaml
	NEUROSIM_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest -n 2 -p no:cacheprovider \
		-rP --timeout 0 tests/test_fuzz.py::test_fuzz_system_files tests/test_fuzz.py::test_fuzz_import_iqr

lint: $(BIN)/neurosim
	$(BIN)/ruff check neurosim models tests tools
	$(BIN)/mypy

reproduce: $(BIN)/neurosim
	$(BIN)/python tools/reproduce_paper.py --seeds $(SEEDS) --experiments $(EXPERIMENTS) \
		--workers $(WORKERS) -o results

bench: $(BIN)/neurosim
	$(BIN)/python tools/bench_engine.py

clean:
	rm -rf $(VENV) traces results .pytest_cache .mypy_cache *.egg-info
