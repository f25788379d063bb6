"""glibc's kept heap (custom_policies.memory.keep_freed_memory) against its default, per pixel trunk.

keep_freed_memory serves large blocks from the heap and keeps freed ones, which pays for the paper
CNN's batches of hundreds of MB. This bench times what it does to the other pixel trunks' update:
one PPO update of pixel-ppo (16 envs x 32 steps of real fast-renderer frames, its 10 epochs of
batch 256, SB3's ``PPO.train``) with pixel-ppo's trunk as the YAML gives it and with any ``--set``
variants, each side in a fresh spawned process (the allocator setting is process-wide), the sides
alternating over ``--rounds`` rounds. harness.train keeps the heap only for trunks that say
``heap_batches`` (the paper CNN).

Run: .venv/bin/python bench/bench_heap.py --threads 2 [--variant policy.extractor_kwargs.map_stride=2]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import torch as th
from bench_pixels import median_in_fresh_process


def _update_times(overrides: list[str], heap: bool, updates: int, threads: int, out: mp.Queue) -> None:
    """In a fresh process: seconds per pixel-ppo update (``model.train()``) with ``overrides``."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger

    from custom_policies.memory import keep_freed_memory
    from harness.build import build_model
    from harness.config import load_experiment
    from harness.envs import make_vec_env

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
    times: dict[tuple[str, bool], list[float]] = {}
    for round_ in range(args.rounds):
        for name, overrides in trunks.items():
            sides = (False, True) if round_ % 2 == 0 else (True, False)
            for heap in sides:
                seconds = update_s(overrides, heap, args.updates, args.threads)
                times.setdefault((name, heap), []).append(seconds)
                label = "kept heap" if heap else "glibc default"
                print(f"round {round_ + 1}, {name}, {label}: {seconds:.3f} s an update", flush=True)
    for name in trunks:
        default, kept = (statistics.mean(times[name, heap]) for heap in (False, True))
        print(
            f"{name}: {default:.3f} s an update with glibc's default allocator, {kept:.3f} s with the "
            f"kept heap: kept / default {kept / default:.3f} (means over {args.rounds} rounds, "
            f"{args.threads} threads)"
        )


if __name__ == "__main__":
    main()
