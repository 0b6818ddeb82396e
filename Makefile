# Every target creates .venv on first use, pinned to the local CPU wheel of torch.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# dev: the test tools; docs, mpe and ray: so that the docs build, the MPE conformance tests and
# the Ray backend test run instead of skipping.
EXTRAS ?= dev,docs,mpe,ray

.PHONY: demo test test-fast lint format bench docs clean

$(STAMP): pyproject.toml constraints.txt
	test -d $(VENV) || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt -e ".[$(EXTRAS)]"
	touch $(STAMP)

# The demo computes the figure's columns that need no training (about 20 s); the full figure is
# `effcomm reproduce bsc_grid_world --fidelity quick` (it trains the joint and separate agents).
DEMO_COLUMNS := OPT (HC),OPT (RC),LB,OPT_NOISY (HC),OPT_NOISY (RC),LB_NOISY

demo: $(STAMP)  ## quick reproduction of one figure
	$(BIN)/effcomm reproduce bsc_grid_world --fidelity quick --columns "$(DEMO_COLUMNS)" --out results/demo

test: $(STAMP)  ## lint, then the test suite
	$(BIN)/ruff check .
	$(BIN)/pytest -q

# Local runs only: leaves out the tests marked slow (learning-quality and end-to-end runs);
# `make test`, which CI runs, runs every test.
test-fast: $(STAMP)  ## lint, then the tests not marked slow
	$(BIN)/ruff check .
	$(BIN)/pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python bench/bench_env.py
	$(BIN)/python bench/bench_hamming.py

docs: $(STAMP)  ## the documentation site (user guide + API reference) into site/
	$(BIN)/mkdocs build --strict

clean:
	rm -rf $(VENV) results site
