"""The greedy test loop: ``harness.episodes.run_episodes`` against the loop it replaced.

The loop it replaced played each test episode in SB3's one-env DummyVecEnv and asked
``model.predict`` for every action. ``run_episodes`` now steps a state env itself and takes
``custom_policies.greedy``'s short path for SB3's and sb3-contrib's MLP policies (the harness's own
DQN policy already had one). This bench loads finished run folders, plays the first ``--episodes``
test seeds both ways, alternating the sides over ``--rounds`` rounds in this one process with one
torch thread, checks that both give the same scores, and prints seconds per 1,000 env steps
(median over the rounds) and the ratio new / old. A run that scores 500 makes 500 steps an episode,
so its test of 100 episodes is 50,000 steps.

Run: .venv/bin/python bench/bench_test.py [RUN_DIR ...]
(default: seed 0 of dqn-zoo, qrdqn-zoo, ppo-sb3, trpo-zoo and dqn-v2 under runs/, as
``make reproduce`` leaves them)
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from harness.config import Experiment, read_run_config
from harness.envs import frame_stack, make_env
from harness.episodes import held_out_seeds, run_episodes
from harness.safe_load import load_model

ROWS = ("dqn-zoo", "qrdqn-zoo", "ppo-sb3", "trpo-zoo", "dqn-v2")


def old_loop(model: BaseAlgorithm, config: Experiment, seeds: list[int]) -> list[int]:
    """The loop before 2026-12-15: each episode in a one-env DummyVecEnv, ``model.predict`` a step."""
    scores = []
    for seed in seeds:
        env = frame_stack(DummyVecEnv([lambda: make_env(config)]), config)
        env.seed(seed)
        obs, steps, done = env.reset(), 0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)  # type: ignore[arg-type]  # an array
            obs, _, dones, _ = env.step(action)
            steps, done = steps + 1, bool(dones[0])
        env.close()
        scores.append(steps)
    return scores


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="*", type=Path, help="finished run folders")
    parser.add_argument("--episodes", type=int, default=20, help="test seeds played each way a round")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    run_dirs = args.run_dirs or [Path("runs") / row / "seed-0" for row in ROWS]
    missing = [str(d) for d in run_dirs if not (d / "model.zip").is_file()]
    if missing:
        print(f"bench_test: skipped, no finished run in {', '.join(missing)} (make reproduce writes them)")
        return 0
    th.set_num_threads(1)
    seeds = held_out_seeds(args.episodes)
    print(f"{args.episodes} test episodes each way, {args.rounds} alternating rounds, 1 torch thread")
    print("| run | steps | old s / 1k steps | new s / 1k steps | new / old | same scores |")
    print("| --- | --- | --- | --- | --- | --- |")
    for run_dir in run_dirs:
        config, _ = read_run_config(run_dir / "config.yaml")
        model = load_model(config, run_dir / "model.zip", device="cpu")
        times: dict[str, list[float]] = {"old": [], "new": []}
        results: dict[str, list[int]] = {}
        for _ in range(args.rounds):
            for side, loop in (("old", old_loop), ("new", run_episodes)):
                start = time.perf_counter()
                results[side] = loop(model, config, seeds)
                times[side].append(time.perf_counter() - start)
        steps = sum(results["new"])
        old, new = (1000 * statistics.median(times[side]) / steps for side in ("old", "new"))
        same = results["old"] == results["new"]
        print(f"| {run_dir} | {steps} | {old:.3f} | {new:.3f} | {new / old:.3f} | {same} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
