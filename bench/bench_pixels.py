"""Pixel costs, all measured in this one run: preprocessing, the paper CNN's step, pixel agents' steps/s.

1. Frames/s of raw ``env.render()`` against the PixelObservation wrapper (render + crop +
   downsample + binarise), and the preprocessing alone as a share of render time (goal <= 10%).
2. The paper CNN's batch-32 RMSprop gradient step (PaperDQN.train on real frames in its replay
   buffer): plain fp32 (torch's RMSprop, contiguous layout, glibc's default allocator) against the
   fast path (bf16 autocast on the convolutions, channels_last, ChunkedRMSprop, kept heap). Each
   variant runs in its own spawned process, since the allocator setting is process-wide. Also
   shown: fp32 with the fast path's layout, optimizer and heap, to separate what bf16 adds.
   Goal: fast / plain <= 0.33.
3. Env steps/s during training of cnn-dqn-stack (after learning_starts) and cnn-ppo.
Run: make bench-pixels   (or .venv/bin/python bench/bench_pixels.py --steps 5 --threads 2)
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym
import numpy as np
import torch as th

from harness.pixels import CROP_TOP, PixelObservation, binarise

VARIANTS = {
    "plain fp32": ["algo.precision=fp32", "algo.channels_last=false"],
    "fp32, fast layout/optimizer/heap": ["algo.precision=fp32"],
    "fast path (bf16)": ["algo.precision=bf16"],
}


def frame_costs(frames: int, rounds: int = 3) -> dict[str, float]:
    """Median seconds per frame over rounds, on the same visited states: raw render, the wrapper's
    observation (render + preprocessing), and the preprocessing alone, timed right after each
    render as the wrapper runs it (the fresh frame still in cache)."""
    env = PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"))
    env.reset(seed=0)
    states = []
    for _ in range(frames):
        states.append(env.unwrapped.state.copy())
        if env.step(env.action_space.sample())[2]:
            env.reset()
    costs: dict[str, list[float]] = {"render": [], "observation": [], "preprocessing": []}
    for _ in range(rounds):
        render = preprocess = 0.0
        for state in states:
            env.unwrapped.state = state
            start = time.perf_counter()
            frame = env.render()
            rendered = time.perf_counter()
            binarise(frame[CROP_TOP::2, ::2])
            render, preprocess = render + rendered - start, preprocess + time.perf_counter() - rendered
        start = time.perf_counter()
        for state in states:
            env.unwrapped.state = state
            env.observation(None)
        costs["observation"].append((time.perf_counter() - start) / frames)
        costs["render"].append(render / frames)
        costs["preprocessing"].append(preprocess / frames)
    env.close()
    return {name: statistics.median(values) for name, values in costs.items()}


def _cnn_step_times(variant: str, steps: int, threads: int, out: mp.Queue) -> None:
    """In a fresh process: seconds per PaperDQN gradient step of the paper CNN for ``variant``."""
    from stable_baselines3.common.logger import Logger

    from custom_policies.memory import keep_freed_memory
    from harness.build import build_model
    from harness.config import load_experiment
    from harness.envs import make_vec_env

    th.set_num_threads(threads)
    fast = variant != "plain fp32"
    if fast:
        keep_freed_memory()
    config = load_experiment("cnn-dqn", VARIANTS[variant])
    env = make_vec_env(config, seed=0)
    model = build_model(config, env, seed=0)
    if not fast:  # torch's own RMSprop with the same settings
        kwargs = config.policy["optimizer_kwargs"]
        model.policy.optimizer = th.optim.RMSprop(model.q_net.parameters(), lr=2.5e-4, **kwargs)
    model.set_logger(Logger(folder=None, output_formats=[]))
    obs = env.reset()
    for _ in range(200):  # real frames from random play
        action = np.array([env.action_space.sample()])
        next_obs, reward, done, info = env.step(action)
        model.replay_buffer.add(obs, next_obs, action, reward, done, info)
        obs = next_obs
    model.train(1, 32)  # warm-up: first-call costs, optimizer state
    times = []
    for _ in range(steps):
        start = time.perf_counter()
        model.train(1, 32)
        times.append(time.perf_counter() - start)
    out.put(times)


def cnn_step_s(variant: str, steps: int, threads: int) -> float:
    context = mp.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=_cnn_step_times, args=(variant, steps, threads, queue))
    process.start()
    times = queue.get()
    process.join()
    return statistics.median(times)


def training_steps_per_s(experiment: str, steps: int, threads: int) -> float:
    """Env steps/s of ``experiment`` while it trains (timed from the first gradient step on)."""
    from stable_baselines3.common.callbacks import BaseCallback

    from harness.config import load_experiment
    from harness.train import train

    class Clock(BaseCallback):
        def __init__(self, start_at: int) -> None:
            super().__init__()
            self.start_at, self.started = start_at, None

        def _on_step(self) -> bool:
            if self.started is None and self.num_timesteps > self.start_at:
                self.started = (self.num_timesteps, time.perf_counter())
            return True

    start_at = load_experiment(experiment).algo.get("learning_starts", 0)
    budget = [f"budget.timesteps={start_at + steps}"]
    if load_experiment(experiment).budget.episodes:
        budget += ["budget.episodes=null", "budget.stop_score=null"]
    config = load_experiment(experiment, budget)
    th.set_num_threads(threads)
    clock = Clock(start_at)
    with tempfile.TemporaryDirectory() as tmp:
        train(config, 0, Path(tmp) / "run", progress_bar=False, callbacks=[clock])
        end = time.perf_counter()
    first_step, started = clock.started
    return (start_at + steps - first_step) / (end - started)


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--frames", type=int, default=1000, help="frames for the preprocessing bench")
    parser.add_argument("--steps", type=int, default=5, help="timed CNN gradient steps per variant")
    parser.add_argument("--agent-steps", type=int, default=4096, help="env steps per pixel agent")
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="torch threads")
    args = parser.parse_args()

    frame_costs(100, rounds=1)  # warm-up: pygame's first frames
    cost = frame_costs(args.frames)
    print(
        f"frames/s: render {1 / cost['render']:.0f}, PixelObservation {1 / cost['observation']:.0f}; "
        f"preprocessing alone {cost['preprocessing'] * 1e6:.0f} us/frame = "
        f"{100 * cost['preprocessing'] / cost['render']:.1f}% of render time (goal <= 10%)"
    )

    times = {}
    for variant in VARIANTS:
        times[variant] = cnn_step_s(variant, args.steps, args.threads)
        print(f"paper CNN step, {variant}: {times[variant]:.3f} s (median of {args.steps})", flush=True)
    plain, fast = times["plain fp32"], times["fast path (bf16)"]
    print(f"paper CNN step ratio fast / plain fp32: {fast / plain:.3f} (goal <= 0.33)")
    print(f"  bf16 alone: {fast / times['fp32, fast layout/optimizer/heap']:.3f} of fp32 on the same path")

    for experiment in ("cnn-dqn-stack", "cnn-ppo"):
        rate = training_steps_per_s(experiment, args.agent_steps, args.threads)
        print(f"{experiment}: {rate:.1f} env steps/s while training ({args.threads} threads)", flush=True)


if __name__ == "__main__":
    main()
