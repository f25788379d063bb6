"""What algo.compile costs and saves: the first train() call of a fresh process (the compile), cold
(an empty Inductor cache) and warm, and the per-step time of the compiled and eager steps.

Each line is a fresh process with one torch thread: the model fills its replay buffer (no training),
then its first gradient step is timed (compiling), then 500 more. Cold uses a new, empty
TORCHINDUCTOR_CACHE_DIR; warm reuses the one the cold run filled.
Run: .venv/bin/python -m bench.bench_compile --experiments ddqn-initial dqn-v2
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from bench.common import ROOT

MEASURE = r"""
import json, sys, time
import torch as th
th.set_num_threads(1)
from stable_baselines3.common.logger import configure
from harness.training.build import build_model
from harness.config.experiment import load_experiment
from harness.envs.make import make_vec_env
config = load_experiment(sys.argv[1], [f"algo.compile={sys.argv[2]}", "algo.learning_starts=1000000"])
model = build_model(config, make_vec_env(config, 0), 0)
model.set_logger(configure(None, []))
model.learn(1000)
start = time.perf_counter(); model.train(1, model.batch_size); first = time.perf_counter() - start
start = time.perf_counter()
for _ in range(500):
    model.train(1, model.batch_size)
print(json.dumps({"first_s": first, "step_ms": (time.perf_counter() - start) * 2}))
"""


def measure(experiment: str, compiled: bool, cache: str) -> dict[str, float]:
    env = {**os.environ, "TORCHINDUCTOR_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
    command = [sys.executable, "-c", MEASURE, experiment, str(compiled).lower()]
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{experiment} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument(
        "--experiments", nargs="+", default=["ddqn-initial", "dqn-v2"], help="DQN-family experiments"
    )
    args = parser.parse_args()
    for experiment in args.experiments:
        with tempfile.TemporaryDirectory() as cache:
            cold, warm = measure(experiment, True, cache), measure(experiment, True, cache)
            eager = measure(experiment, False, cache)
        saved = eager["step_ms"] - warm["step_ms"]
        even = warm["first_s"] * 1e3 / saved if saved > 0 else float("inf")
        print(
            f"{experiment}: compile {cold['first_s']:.1f} s cold, {warm['first_s']:.1f} s warm; "
            "gradient step "
            f"{warm['step_ms']:.3f} ms compiled vs {eager['step_ms']:.3f} ms eager; break-even after "
            f"{even:.0f} gradient steps (warm cache)"
        )


if __name__ == "__main__":
    main()
