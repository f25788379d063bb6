# The verbs users type. Each one creates .venv on first use: torch's CPU build first, then the exact
# versions in requirements.lock (LOCK= resolves afresh from pyproject.toml), then the package with
# its dev, cluster and box2d extras (Ray, for the cluster tests, which the harness runs without;
# box2d, for LunarLander-v3's rows).
VENV ?= .venv
PY := $(VENV)/bin/python
TORCH ?= torch==2.13.0
LOCK ?= requirements.lock
HOST ?= 127.0.0.1
EXTRAS ?= dev,cluster,box2d
INSTALL_LOCKED = $(PY) -m pip install -q -r $(LOCK) && $(PY) -m pip install -q --no-deps -e ".[$(EXTRAS)]"
INSTALL_FREE = $(PY) -m pip install -q -e ".[$(EXTRAS)]"
export SDL_VIDEODRIVER ?= dummy

.PHONY: install lock test test-fast lint format postgres reproduce report tensorboard tune dashboard bench bench-extra bench-pixels bench-seeds clean

$(VENV)/.installed: pyproject.toml $(wildcard $(LOCK))
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "$(TORCH)"
	$(if $(LOCK),$(INSTALL_LOCKED),$(INSTALL_FREE))
	touch $@

install: $(VENV)/.installed

# requirements.lock: every package of the working .venv at its exact version (torch comes from TORCH).
lock:
	test -x $(PY) || $(MAKE) install LOCK=
	$(PY) -m pip freeze --exclude-editable | grep -v -E '^torch==' > requirements.lock

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

format: install
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

# PostgreSQL for the distributed-study tests: installed when missing and we are root with apt.
postgres:
	@command -v initdb >/dev/null 2>&1 || ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || \
	  { if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null; \
	    else echo "postgresql missing and not installable here: its tests will skip"; fi; }

# The whole suite (what CI runs), and all but the tests marked slow (training runs, subprocesses,
# clusters: `pytest -m slow` lists them) in under 2 minutes.
test: lint postgres
	$(PY) -m pytest

test-fast: install postgres
	$(PY) -m pytest -m "not slow" -q

# The paper's whole comparison (README): every experiment x seeds, resumable, then results/.
reproduce: install
	$(PY) -m harness.reproduce $(ARGS)

report: install
	$(PY) -m harness.report

# Servers listen on loopback only; HOST=0.0.0.0 to serve other machines (no authentication).
tensorboard: install
	$(VENV)/bin/tensorboard --logdir runs --host $(HOST)

# make tune METHOD=ddqn [ARGS="--trials 40 --jobs 2"]
tune: install
	$(PY) -m harness.tune $(METHOD) $(ARGS)

# make dashboard [STUDY=ddqn]: optuna-dashboard on the study's journal (or STORAGE=postgresql://...)
STUDY ?= ddqn
$(VENV)/.dashboard: $(VENV)/.installed
	$(PY) -m pip install -q -e ".[dashboard]"
	touch $@

dashboard: $(VENV)/.dashboard
	$(VENV)/bin/optuna-dashboard --host $(HOST) $(or $(STORAGE),runs/studies/$(STUDY)/journal.log)

# The SBX (JAX) anchor of bench_dqn: the [bench] extra, installed beside .venv in $(BENCH_EXTRA)/ (never
# into .venv, so neither `make lock` nor the harness sees JAX). sbx-rl without its SB3/torch
# requirement (the bench's own SB3 and torch serve it), its JAX side held to the lock's shared versions.
BENCH_EXTRA ?= .bench-extra
$(BENCH_EXTRA)/.installed: $(VENV)/.installed
	$(PY) -m pip install -q --target $(BENCH_EXTRA) --no-deps "sbx-rl==0.28.0"
	$(PY) -m pip install -q --target $(BENCH_EXTRA) -c $(LOCK) "jax<0.12" flax optax tfp-nightly
	touch $@

bench-extra: $(BENCH_EXTRA)/.installed

bench: install
	$(PY) -m bench.bench_dqn
	$(PY) -m bench.bench_step_parts
	$(PY) -m bench.bench_flat_adam
	$(PY) -m bench.bench_test
	$(PY) -m bench.bench_speedup
	$(PY) -m bench.bench_ppo
	$(PY) -m bench.bench_tune
	$(PY) -m bench.bench_journal
	$(PY) -m bench.bench_pixels
	$(PY) -m bench.bench_heap --variant policy.extractor_kwargs.map_stride=2
	$(PY) -m bench.bench_keypoints

bench-pixels: install
	$(PY) -m bench.bench_pixels
	$(PY) -m bench.bench_heap --variant policy.extractor_kwargs.map_stride=2
	$(PY) -m bench.bench_keypoints

# The seeds bar, interleaved (about 90 min on 2 cores): not part of `make bench`.
bench-seeds: install
	$(PY) -m bench.bench_seeds --out $(or $(OUT),bench-seeds-out)

clean:
	rm -rf $(VENV) $(BENCH_EXTRA) .pytest_cache .ruff_cache
