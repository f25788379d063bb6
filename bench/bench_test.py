"""The greedy test loop: ``harness.envs.episodes.run_episodes`` against the loop it replaced.

The loop it replaced played each test episode in SB3's one-env DummyVecEnv and asked
``model.predict`` for every action. ``run_episodes`` now steps a state env itself and takes
``custom_policies.speed.greedy``'s short path for SB3's and sb3-contrib's MLP policies (the harness's own
DQN policy already had one). This bench loads finished run folders, plays the first ``--episodes``
test seeds both ways, alternating the sides over ``--rounds`` rounds in this one process with one
torch thread, checks that both give the same scores, and prints seconds per 1,000 env steps
(median over the rounds) and the ratio new / old. A run that scores 500 makes 500 steps an episode,
so its test of 100 episodes is 50,000 steps.

``--batch K`` adds two sides: the same seeds K side by side (``test.batch``), whose actions must be
those of one at a time (``harness.envs.episodes.greedy_predictor``), once with state CartPole stepped in
arrays (``harness.envs.cartpole_batch``, what ``run_episodes`` does) and once in each episode's own env.

Run: .venv/bin/python -m bench.bench_test [RUN_DIR ...] [--batch 100]
(default: seed 0 of dqn-zoo, qrdqn-zoo, ppo-sb3, trpo-zoo and dqn-v2 under runs/, as
``make reproduce`` leaves them)
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable
from pathlib import Path

import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from bench.common import medians
from harness.config.experiment import Experiment, read_run_config
from harness.envs.episodes import held_out_seeds, run_episodes
from harness.envs.make import frame_stack, make_env
from harness.training.safe_load import load_model

ROWS = ("dqn-zoo", "qrdqn-zoo", "ppo-sb3", "trpo-zoo", "dqn-v2")


def old_loop(model: BaseAlgorithm, config: Experiment, seeds: list[int]) -> list[int]:
    """The loop it replaced: each episode in a one-env DummyVecEnv, ``model.predict`` a step."""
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


def envs_loop(model: BaseAlgorithm, config: Experiment, seeds: list[int]) -> list[int]:
    """``run_episodes`` with each episode in its own env, as before state CartPole was stepped in arrays."""
    return run_episodes(model, config, seeds, arrays=False)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="*", type=Path, help="finished run folders")
    parser.add_argument("--episodes", type=int, default=20, help="test seeds played each way a round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--batch",
        type=int,
        default=1,
        help="also play the seeds K side by side (test.batch: K; a state row's default is 100) and "
        "give its time and ratio to one at a time",
    )
    args = parser.parse_args()
    run_dirs = args.run_dirs or [Path("runs") / row / "seed-0" for row in ROWS]
    missing = [str(d) for d in run_dirs if not (d / "model.zip").is_file()]
    if missing:
        print(f"bench_test: skipped, no finished run in {', '.join(missing)} (make reproduce writes them)")
        return 0
    if args.batch < 1:
        print(f"bench_test: --batch must be positive, got {args.batch}", file=sys.stderr)
        return 2
    th.set_num_threads(1)
    seeds = held_out_seeds(args.episodes)
    batched = args.batch > 1
    print(f"{args.episodes} test episodes each way, {args.rounds} alternating rounds, 1 torch thread")
    extra = f" batch {args.batch} s / 1k steps | batch {args.batch} / new |" if batched else ""
    extra += f" batch {args.batch}, own envs, s / 1k steps | arrays / own envs |" if batched else ""
    print(f"| run | steps | old s / 1k steps | new s / 1k steps | new / old |{extra} same scores |")
    print("| --- | --- | --- | --- | --- |" + (" --- | --- | --- | --- |" if batched else "") + " --- |")
    for run_dir in run_dirs:
        config, _ = read_run_config(run_dir / "config.yaml")
        config = dataclasses.replace(config, test_batch=1)  # "new": one at a time, as before
        model = load_model(config, run_dir / "model.zip", device="cpu")
        Loop = Callable[[BaseAlgorithm, Experiment, list[int]], list[int]]
        sides: dict[str, tuple[Loop, Experiment]] = {"old": (old_loop, config), "new": (run_episodes, config)}
        if batched:
            sides["batch"] = (run_episodes, dataclasses.replace(config, test_batch=args.batch))
            sides["envs"] = (envs_loop, dataclasses.replace(config, test_batch=args.batch))
        times: dict[str, list[float]] = {side: [] for side in sides}
        results: dict[str, list[int]] = {}
        for _ in range(args.rounds):
            for side, (play, played) in sides.items():
                start = time.perf_counter()
                results[side] = play(model, played, seeds)
                times[side].append(time.perf_counter() - start)
        steps = sum(results["new"])
        per_k = {side: 1000 * median / steps for side, median in medians(times).items()}
        same = all(result == results["old"] for result in results.values())
        old, new = per_k["old"], per_k["new"]
        row = f"| {run_dir} | {steps} | {old:.3f} | {new:.3f} | {new / old:.3f} |"
        if batched:
            row += f" {per_k['batch']:.3f} | {per_k['batch'] / per_k['new']:.3f} |"
            row += f" {per_k['envs']:.3f} | {per_k['batch'] / per_k['envs']:.3f} |"
        print(f"{row} {same} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
