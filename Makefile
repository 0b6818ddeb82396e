# Every target creates .venv on first use, pinned to the local CPU wheel of torch.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# dev: the test tools; docs, mpe, ray, torchrl and sb3: so that the docs build, the MPE
# conformance tests, the Ray backend tests, TorchRL's IPPO / MAPPO and the SuperSuit + SB3 path
# run instead of skipping.
EXTRAS ?= dev,docs,mpe,ray,torchrl,sb3

.PHONY: demo test test-fast lint format bench docs clean

$(STAMP): pyproject.toml constraints.txt
	test -d $(VENV) || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt -e ".[$(EXTRAS)]"
	touch $(STAMP)

# The demo (75 s after the install, about 1.5 min, in a fresh clone on 2 idle cores): a (7,4)
# code learned from the reward alone (A2C) against Hamming(7,4) and the sphere-packing bound,
# then the BSC grid world's separate learning (a DQN guide that learns to act, its moves sent
# with Hamming(7,4)) against OPT and LB. The whole grid-world figure, with
# the joint agents, is `effcomm reproduce bsc_grid_world --fidelity quick` (minutes).
DEMO_CODING := HAMMING,A2C,SP59
DEMO_COLUMNS := HAMMING (HC),HAMMING (RC),OPT (HC),OPT (RC),LB,OPT_NOISY (HC),OPT_NOISY (RC),LB_NOISY

demo: $(STAMP)  ## quick reproductions: a learned code, and a learned guide with Hamming(7,4) in the grid world
	$(BIN)/effcomm reproduce ch_coding_bler --fidelity quick --columns "$(DEMO_CODING)" --out results/demo --jobs 2 --threads 1
	$(BIN)/effcomm reproduce bsc_grid_world --fidelity quick --columns "$(DEMO_COLUMNS)" --out results/demo --jobs 2 --threads 1

# The suite on TEST_WORKERS pytest-xdist workers (0: in this process), a test file per worker at
# a time (a file's module-scoped fixtures, the trained agents, then train once), torch on one
# thread each.
TEST_WORKERS ?= 2
PYTEST := OMP_NUM_THREADS=1 $(BIN)/pytest -q -n $(TEST_WORKERS) --dist loadfile

test: $(STAMP)  ## lint, then the test suite
	$(BIN)/ruff check .
	$(PYTEST)

# Local runs only: leaves out the tests marked slow (learning-quality and end-to-end runs);
# `make test`, which CI runs, runs every test.
test-fast: $(STAMP)  ## lint, then the tests not marked slow
	$(BIN)/ruff check .
	$(PYTEST) -m "not slow"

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
