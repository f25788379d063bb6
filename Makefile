# The verbs users type. Each one creates .venv on first use (torch's CPU build first, then the package).
VENV ?= .venv
PY := $(VENV)/bin/python
TORCH ?= torch==2.13.0
export SDL_VIDEODRIVER ?= dummy

.PHONY: install test lint format reproduce report tensorboard bench clean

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

# The paper's whole comparison (README): every experiment x seeds, resumable, then results/.
reproduce: install
	$(PY) -m harness.reproduce $(ARGS)

report: install
	$(PY) -m harness.report

tensorboard: install
	$(VENV)/bin/tensorboard --logdir runs

bench: install
	$(PY) bench/bench_dqn.py
	$(PY) bench/bench_ppo.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
