"""Steps/s of the harness's DQN (ddqn-initial, all paper metrics on) against plain SB3 DQN.

Both train the paper network (4-512-256-64-2), train_freq 1, batch 32, buffer 2000, RMSprop, on
the same number of env steps, in this one process, alternating, several rounds. Prints each
round and the ratio of median steps/s (harness / SB3); the goal is >= 0.95.
Run: make bench   (or .venv/bin/python bench/bench_dqn.py --steps 6000 --rounds 3)
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.logger import configure

from harness.config import load_experiment
from harness.envs import make_vec_env
from harness.train import train


def harness_steps_per_s(steps: int, seed: int) -> float:
    config = load_experiment(
        "ddqn-initial", ["budget.episodes=null", f"budget.timesteps={steps}", "budget.stop_score=null"]
    )
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        train(config, seed, Path(tmp) / "run", progress_bar=False)
        return steps / (time.perf_counter() - start)


def sb3_steps_per_s(steps: int, seed: int) -> float:
    config = load_experiment("ddqn-initial")
    env = make_vec_env(config, seed)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        model = DQN(
            "MlpPolicy",
            env,
            learning_rate=2.5e-4,
            buffer_size=2000,
            learning_starts=999,
            batch_size=32,
            gamma=0.95,
            train_freq=1,
            gradient_steps=1,
            target_update_interval=500,
            seed=seed,
            device="cpu",
            policy_kwargs={
                "net_arch": [512, 256, 64],
                "optimizer_class": th.optim.RMSprop,
                "optimizer_kwargs": {"alpha": 0.95, "eps": 0.01},
            },
        )
        model.set_logger(configure(tmp, ["tensorboard"]))
        model.learn(steps)
        model.save(Path(tmp) / "model.zip")
        return steps / (time.perf_counter() - start)


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--steps", type=int, default=6000, help="env steps per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="measurements of each, alternating")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    harness_steps_per_s(1500, seed=99)  # warm-up: imports, allocator, first-call costs
    sb3_steps_per_s(1500, seed=99)
    ours, theirs = [], []
    for round_ in range(args.rounds):
        pair = [("harness", harness_steps_per_s), ("sb3", sb3_steps_per_s)]
        for name, measure in pair if round_ % 2 == 0 else pair[::-1]:
            rate = measure(args.steps, seed=round_)
            (ours if name == "harness" else theirs).append(rate)
            print(f"round {round_}: {name:<7} {rate:7.1f} steps/s")
    ratio = statistics.median(ours) / statistics.median(theirs)
    print(
        f"torch threads {th.get_num_threads()}; median steps/s: harness {statistics.median(ours):.1f}, "
        f"SB3 {statistics.median(theirs):.1f}; ratio {ratio:.3f} (goal >= 0.95)"
    )


if __name__ == "__main__":
    main()
