"""Wall time of the paper's PPO (40k steps) against ppo-sb3 and ppo-zoo, and the time each needs to 500.

For each seed, each experiment trains at its own budget with a periodic greedy evaluation (every
2,000 env steps, 5 episodes on evaluation seeds); the time to 500 is the training time (the
evaluations left out) at the first evaluation whose mean is 500. All in one run, same seeds.
Run: .venv/bin/python -m bench.bench_ppo --seeds 3
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch as th

from bench.common import medians, ratios
from harness.config.experiment import load_experiment
from harness.training.budget import PeriodicEval
from harness.training.train import train

EXPERIMENTS = ("ppo", "ppo-sb3", "ppo-zoo")


def measure(experiment: str, seed: int, every: int) -> tuple[float, dict | None]:
    config = load_experiment(experiment)
    evaluation = PeriodicEval(config, every=every, episodes=5)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        train(config, seed, Path(tmp) / "run", progress_bar=False, callbacks=[evaluation])
        wall = time.perf_counter() - start - evaluation.eval_seconds
    return wall, evaluation.first_reaching(500)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 for every experiment")
    parser.add_argument("--every", type=int, default=2000, help="env steps between evaluations")
    args = parser.parse_args()
    th.set_num_threads(1)
    walls: dict[str, list[float]] = {name: [] for name in EXPERIMENTS}
    to_500: dict[str, list[float]] = {name: [] for name in EXPERIMENTS}
    for seed in range(args.seeds):
        for name in EXPERIMENTS:
            wall, first = measure(name, seed, args.every)
            walls[name].append(wall)
            if first:
                to_500[name].append(first["wall_s"])
            reached = f"500 at {first['timesteps']} steps, {first['wall_s']:.1f} s" if first else "never 500"
            print(f"seed {seed} {name:<8} wall {wall:6.1f} s; {reached}")
    median_wall = medians(walls)
    relative = ratios(median_wall, "ppo")
    median_500 = medians({name: times for name, times in to_500.items() if times})
    for name in EXPERIMENTS:
        reach = f"{median_500[name]:.1f} s" if name in median_500 else "n/a"
        print(
            f"{name:<8} median wall {median_wall[name]:6.1f} s ({relative[name]:.2f}x ppo); "
            f"median time to 500 {reach} ({len(to_500[name])}/{args.seeds} seeds reached it)"
        )


if __name__ == "__main__":
    main()
