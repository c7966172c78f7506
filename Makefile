# khepera-emo: `make run` sets up .venv and runs the main job; `make test` sets up .venv and runs every test.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= disable

.PHONY: run test lint bench setup clean browser notebooks

setup: $(STAMP)

# torch first, pinned: this machine has a local CPU build of 2.13.0; an open range would pull a CUDA build.
$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,notebooks,cluster,gym,fit]"
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/khepera-emo experiment --preset quick --out runs/quick --force
	$(VENV)/bin/khepera-emo report runs/quick
	@echo "Table 4: runs/quick/table4.md   Figure 11: runs/quick/figure11.png"

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

# Headless Chromium for the replay test (Debian's package; installed when missing and running as root, as CI does).
browser:
	@if [ ! -x /usr/bin/chromium ] && [ "$$(id -u)" = 0 ]; then \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; fi

test: lint browser
	$(PY) -m pytest -q -n 2 -m "not slow"
	$(PY) -m pytest -q -n 2 --dist loadfile -m slow

# Executes the three notebooks (jupytext source → an executed .ipynb beside it, ignored by git); their inputs default to
# committed runs (results/paper-v2, results/paper) and a log that `make notebooks` records first (runs/run.mcap).
notebooks: $(STAMP)
	test -f runs/run.mcap || $(VENV)/bin/khepera-emo record --steps 3000 --out runs/run.mcap
	KHEPERA_LOG=$(CURDIR)/runs/run.mcap $(VENV)/bin/jupytext --to ipynb --execute notebooks/emotion_traces.py
	KHEPERA_RUN=$(CURDIR)/results/paper-v2 $(VENV)/bin/jupytext --to ipynb --execute notebooks/learning_curves.py
	$(VENV)/bin/jupytext --to ipynb --execute notebooks/inspection.py
	@echo "executed: notebooks/*.ipynb (open them with: .venv/bin/jupyter lab notebooks/)"

bench: $(STAMP)
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
