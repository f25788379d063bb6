"""glibc's kept heap (custom_policies.speed.memory.keep_freed_memory) against its default, per pixel trunk.

keep_freed_memory serves large blocks from the heap and keeps freed ones, which pays for the paper
CNN's batches of hundreds of MB. This bench times what it does to the other pixel trunks' update:
one PPO update of pixel-ppo (16 envs x 32 steps of real fast-renderer frames, its 10 epochs of
batch 256, SB3's ``PPO.train``) with pixel-ppo's trunk as the YAML gives it and with any ``--set``
variants, each side in a fresh spawned process (the allocator setting is process-wide), the sides
alternating over ``--rounds`` rounds (ABBA: each round runs the last one's order reversed).
harness.train keeps the heap only for trunks that say ``heap_batches`` (the paper CNN).

Run: .venv/bin/python -m bench.bench_heap --threads 2 [--variant policy.extractor_kwargs.map_stride=2]
"""

from __future__ import annotations

import argparse
import functools
import multiprocessing as mp
import os
import statistics
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import torch as th

from bench.common import alternate, median_in_fresh_process


def _update_times(overrides: list[str], heap: bool, updates: int, threads: int, out: mp.Queue) -> None:
    """In a fresh process: seconds per pixel-ppo update (``model.train()``) with ``overrides``."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger

    from custom_policies.speed.memory import keep_freed_memory
    from harness.config.experiment import load_experiment
    from harness.envs.make import make_vec_env
    from harness.training.build import build_model

    class Nothing(BaseCallback):
        def _on_step(self) -> bool:
            return True

    th.set_num_threads(threads)
    if heap:
        keep_freed_memory()
    config = load_experiment("pixel-ppo", overrides)
    model = build_model(config, make_vec_env(config, seed=0), seed=0)
    model._setup_learn(10**6, None)
    model.set_logger(Logger(folder=None, output_formats=[]))
    callback = Nothing()
    callback.init_callback(model)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)  # real frames
    model.train()  # warm-up: first-call costs, optimizer state
    times = []
    for _ in range(updates):
        start = time.perf_counter()
        model.train()
        times.append(time.perf_counter() - start)
    out.put(times)


def update_s(overrides: list[str], heap: bool, updates: int, threads: int) -> float:
    """The median seconds of ``updates`` pixel-ppo updates in a fresh process."""
    return median_in_fresh_process(_update_times, overrides, heap, updates, threads)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="torch threads")
    parser.add_argument("--updates", type=int, default=5, help="timed updates per process")
    parser.add_argument("--rounds", type=int, default=2, help="rounds, the sides alternating")
    parser.add_argument(
        "--variant", action="append", default=[], help="a --set override for a second trunk (repeatable)"
    )
    args = parser.parse_args()
    trunks = {"pixel-ppo.yaml": [], **({" ".join(args.variant): args.variant} if args.variant else {})}
    labels = {False: "glibc default", True: "kept heap"}
    sides = {
        f"{name}, {label}": functools.partial(update_s, overrides, heap, args.updates, args.threads)
        for name, overrides in trunks.items()
        for heap, label in labels.items()
    }

    def show(round_: int, side: str, seconds: float) -> None:
        print(f"round {round_ + 1}, {side}: {seconds:.3f} s an update", flush=True)

    times = alternate(sides, args.rounds, each=show)
    for name in trunks:
        default, kept = (statistics.mean(times[f"{name}, {label}"]) for label in labels.values())
        print(
            f"{name}: {default:.3f} s an update with glibc's default allocator, {kept:.3f} s with the "
            f"kept heap: kept / default {kept / default:.3f} (means over {args.rounds} rounds, "
            f"{args.threads} threads)"
        )


if __name__ == "__main__":
    main()
