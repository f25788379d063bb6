# The verbs users type. Each one creates .venv on first use (torch's CPU build first, then the package).
VENV ?= .venv
PY := $(VENV)/bin/python
TORCH ?= torch==2.13.0
export SDL_VIDEODRIVER ?= dummy
PAPER_EXPERIMENTS := dqn-initial ddqn-initial dueling-initial dqn-v2 ddqn-v2 ppo

.PHONY: install test lint format reproduce tensorboard bench clean

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "$(TORCH)"
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

install: $(VENV)/.installed

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: install
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

test: lint
	$(PY) -m pytest

# Seed 0 of each paper experiment, trained and tested; finished runs are kept.
reproduce: install
	@for exp in $(PAPER_EXPERIMENTS); do \
	  if [ "$$(head -n1 runs/$$exp/seed-0/status 2>/dev/null)" = done ]; then echo "$$exp: done, kept"; \
	  else $(PY) -m harness.train $$exp --seed 0 || exit $$?; fi; \
	done

tensorboard: install
	$(VENV)/bin/tensorboard --logdir runs

bench: install
	$(PY) bench/bench_dqn.py
	$(PY) bench/bench_ppo.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
