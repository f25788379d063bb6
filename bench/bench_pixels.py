"""Pixel costs, all measured in this one run: preprocessing, the paper CNN's step, pixel agents' steps/s.

1. Frames/s of raw ``env.render()`` against the PixelObservation wrapper (render + crop +
   downsample + binarise), and the preprocessing alone as a share of render time (goal <= 10%).
2. The paper CNN's batch-32 RMSprop gradient step (PaperDQN.train on real frames in its replay
   buffer): plain fp32 (the dense trunk, torch's RMSprop, contiguous layout, glibc's default
   allocator) against the fast path (cnn-dqn.yaml's speed settings: the trunk computed near drawn
   pixels only, ``policy.extractor_kwargs.background``; channels_last, ChunkedRMSprop with its large
   tensors fused into one compiled pass, kept heap). Each variant runs in its own spawned process,
   since the allocator setting is process-wide. Also shown: the fast path with the dense trunk, to
   separate what the background trunk adds; with ``precision: auto`` (bf16 autocast on the trunk
   where the CPU has AMX or AVX512-BF16); with
   RMSprop in eager chunks, to separate what the fused pass adds, and the fast path with autograd's
   backward through the dense head too (the plain variant's), to separate what the written-out head
   adds (the products over s's rows only, the weight gradient written once in place). Goal: fast /
   plain <= 0.15.
3. Env steps/s during training of cnn-dqn-stack (after learning_starts) and cnn-ppo.
4. The fast renderer (env.renderer: fast, harness.envs.fast_render) against render() + PixelObservation,
   both timed in this run on the same visited states: frames/s one state per call (the per-env
   wrapper) and in batches (VecFastPixels: n_envs states per call, and large batches); goal >= 20x.
   Then the pixel agreement with pygame's frames over --states random states in the non-terminal
   box plus real trajectories, at downsample 2, 4 and 8, and where any mismatch falls: within one
   pixel of an edge of the pygame frame (full resolution) or elsewhere.
5. The share of the paper CNN's pool cells the background trunk computes (``cells``, printed before
   section 2 too): on fast-renderer frames of 1,000 visited states, the white pixels and the dirty
   cells of each pool.
6. The paper cnn-dqn's greedy test (pygame frames, an untrained network, --test-episodes held-out
   seeds): test frames/s one episode at a time (test.batch: 1, a batch-1 forward a step) against
   cnn-dqn.yaml's test.batch, alternating over two rounds in this run, and that the scores agree.
Run: make bench-pixels   (or .venv/bin/python -m bench.bench_pixels --steps 5 --threads 2)
     one section: --only render (about a minute), --only preprocessing, --only cells (seconds),
     --only cnn (with cells), --only agents, --only test
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import tempfile
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym
import numpy as np
import torch as th

from bench.common import median_in_fresh_process, medians
from harness.envs.fast_render import Geometry, renderer
from harness.envs.pixels import CROP_TOP, FastPixelObservation, PixelObservation, binarise

VARIANTS = {
    "plain fp32": [
        "algo.precision=fp32",
        "algo.channels_last=false",
        "policy.extractor_kwargs.background=null",
    ],
    "fast path": [],  # cnn-dqn.yaml's own speed settings
    "fast path, dense trunk": ["policy.extractor_kwargs.background=null"],
    "fast path, precision auto": ["algo.precision=auto"],
    "fast path, RMSprop in eager chunks": ["policy.optimizer_kwargs.fuse_large=false"],
    "fast path, autograd's dense head": [],
    "fast path, glibc's default heap": [],
    "fast path, torch's RMSprop (foreach)": ["policy.optimizer_kwargs.foreach=true"],
}
# what a variant turns off through custom_policies.speed's switch
SWITCHED_OFF = {"fast path, glibc's default heap": "heap", "fast path, torch's RMSprop (foreach)": "flat"}
AUTOGRAD = ("plain fp32", "fast path, autograd's dense head")  # autograd for the whole network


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
    return medians(costs)


def _cnn_step_times(variant: str, steps: int, threads: int, out: mp.Queue) -> None:
    """In a fresh process: seconds per PaperDQN gradient step of the paper CNN for ``variant``."""
    from stable_baselines3.common.logger import Logger

    from custom_policies.speed.memory import keep_freed_memory
    from harness.config.experiment import load_experiment
    from harness.envs.make import make_vec_env
    from harness.training.build import build_model

    os.environ["HARNESS_SPEED_OFF"] = SWITCHED_OFF.get(variant, "")  # before the model is built
    th.set_num_threads(threads)
    fast = variant != "plain fp32"
    if fast:
        keep_freed_memory()
    config = load_experiment("cnn-dqn", VARIANTS[variant])
    env = make_vec_env(config, seed=0)
    model = build_model(config, env, seed=0)
    if not fast:  # torch's own RMSprop with the same settings
        kwargs = {k: v for k, v in config.policy["optimizer_kwargs"].items() if k != "fuse_large"}
        model.policy.optimizer = th.optim.RMSprop(model.q_net.parameters(), lr=2.5e-4, **kwargs)
    if variant in AUTOGRAD:
        model._dense = None  # autograd's backward through the whole network, as SB3's DQN.train runs it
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
    return median_in_fresh_process(_cnn_step_times, variant, steps, threads)


def training_steps_per_s(experiment: str, steps: int, threads: int) -> float:
    """Env steps/s of ``experiment`` while it trains (timed from the first gradient step on)."""
    from stable_baselines3.common.callbacks import BaseCallback

    from harness.config.experiment import load_experiment
    from harness.training.train import train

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


def preprocessing_section(frames: int) -> None:
    """Section 1: render() against PixelObservation, and the preprocessing's share."""
    frame_costs(100, rounds=1)  # warm-up: pygame's first frames
    cost = frame_costs(frames)
    print(
        f"frames/s: render {1 / cost['render']:.0f}, PixelObservation {1 / cost['observation']:.0f}; "
        f"preprocessing alone {cost['preprocessing'] * 1e6:.0f} us/frame = "
        f"{100 * cost['preprocessing'] / cost['render']:.1f}% of render time (goal <= 10%)"
    )


def dirty_share(frames: int) -> None:
    """The share of the paper CNN's second-pool cells that the background trunk computes (the rest
    take the background's value), on fast-renderer 120x300 frames of visited states."""
    from custom_policies.speed.background import dirty_cells

    observations = th.as_tensor(renderer(2, CROP_TOP, Geometry())(visited_states(frames))).float()
    observations = observations.reshape(frames, 1, *observations.shape[-2:])
    first, second = dirty_cells(observations, 1.0)
    sizes = [observations.shape[-2:]]
    for _ in range(2):  # each pool's output: conv 3x3 unpadded, then max-pool 2
        sizes.append(tuple((side - 2) // 2 for side in sizes[-1]))
    cells = [frames * rows * columns for rows, columns in sizes[1:]]
    print(
        f"background trunk on {frames} visited states' frames: {observations.mean():.1%} white pixels; "
        f"dirty cells {len(first) / cells[0]:.1%} of pool 1's, {len(second) / cells[1]:.1%} of pool 2's"
    )


def cnn_section(steps: int, threads: int) -> None:
    """Section 2: the paper CNN's gradient step, plain fp32 against the fast path."""
    from custom_policies.speed.precision import resolve_precision

    dtype = resolve_precision("auto", th.device("cpu"))
    print(
        f"precision auto on this CPU: {'bf16' if dtype else 'fp32'}"
        + ("" if dtype else " (no AMX or AVX512-BF16: bf16 would be emulated, so the fast path stays fp32)")
    )
    times = {}
    for variant in VARIANTS:
        times[variant] = cnn_step_s(variant, steps, threads)
        print(f"paper CNN step, {variant}: {times[variant]:.3f} s (median of {steps})", flush=True)
    plain, fast = times["plain fp32"], times["fast path"]
    print(f"paper CNN step ratio fast / plain fp32: {fast / plain:.3f} (goal <= 0.15)")
    dense_trunk = times["fast path, dense trunk"]
    print(f"  the background trunk alone: {fast / dense_trunk:.3f} of the dense trunk on the same path")
    auto = times["fast path, precision auto"]
    print(f"  precision auto ({'bf16' if dtype else 'fp32'} here): {auto / fast:.3f} of the fast path's")
    chunked = times["fast path, RMSprop in eager chunks"]
    print(f"  the fused RMSprop pass alone: {fast / chunked:.3f} of the eager chunks on the same path")
    autograd = times["fast path, autograd's dense head"]
    print(f"  the written-out dense head alone: {fast / autograd:.3f} of autograd's on the same path")


def visited_states(count: int, seed: int = 0) -> np.ndarray:
    """CartPole states from random play (episodes restarted), float64 as the env keeps them."""
    env = gym.make("CartPole-v1")
    env.reset(seed=seed)
    env.action_space.seed(seed)
    states = []
    while len(states) < count:
        states.append(np.array(env.unwrapped.state))
        if any(env.step(env.action_space.sample())[2:4]):
            env.reset()
    return np.stack(states)


def render_speed(states: np.ndarray, downsample: int, rounds: int = 3) -> dict[str, float]:
    """Median seconds per frame over rounds, all on ``states``: render() + PixelObservation, the fast
    per-env wrapper (one state per call), and the fast renderer on batches of 4, 8, 16 (pixel-ppo's
    envs) and all states."""
    pygame_env = PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"), downsample)
    fast_env = FastPixelObservation(gym.make("CartPole-v1"), downsample)
    pygame_env.reset(seed=0)
    fast_env.reset(seed=0)
    draw = fast_env.renderer
    costs: dict[str, list[float]] = {"pygame": [], "fast, 1 per call": []}
    batches = (4, 8, 16, len(states))
    for _ in range(rounds):
        for name, env in (("pygame", pygame_env), ("fast, 1 per call", fast_env)):
            start = time.perf_counter()
            for state in states:
                env.unwrapped.state = state
                env.observation(None)
            costs[name].append((time.perf_counter() - start) / len(states))
        for batch in batches:
            start = time.perf_counter()
            for first in range(0, len(states) - batch + 1, batch):
                draw(states[first : first + batch])
            calls = len(states) // batch
            costs.setdefault(f"fast, {batch} per call", []).append(
                (time.perf_counter() - start) / (calls * batch)
            )
    pygame_env.close()
    return medians(costs)


def pygame_frames(states: np.ndarray) -> np.ndarray:
    """gymnasium's rgb_array frame of each state, binarised at full resolution (uncropped)."""
    env = gym.make("CartPole-v1", render_mode="rgb_array")
    env.reset(seed=0)
    frames = np.empty((len(states), env.unwrapped.screen_height, env.unwrapped.screen_width), np.uint8)
    for index, state in enumerate(states):
        env.unwrapped.state = state
        frames[index] = binarise(env.render())
    env.close()
    return frames


def mismatches(states: np.ndarray, frames: np.ndarray, downsample: int) -> dict[str, int]:
    """The fast renderer against PixelObservation's rule (binarise(frame[CROP_TOP::d, ::d])) on the
    same states: pixel counts, and where mismatches fall on the full-resolution pygame frame."""
    reference = frames[:, CROP_TOP::downsample, ::downsample][:, None]
    fast = renderer(downsample, CROP_TOP, Geometry())(states)
    wrong = fast != reference
    # An edge pixel: one of its 8 neighbours (full resolution) has the other value.
    height, width = frames.shape[1:]
    padded = np.pad(frames, ((0, 0), (1, 1), (1, 1)), mode="edge")
    edge = np.zeros(frames.shape, bool)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            edge |= padded[:, dy : dy + height, dx : dx + width] != frames
    near = edge[:, CROP_TOP::downsample, ::downsample][:, None]
    return {
        "pixels": wrong.size,
        "wrong": int(wrong.sum()),
        "frames": len(states),
        "frames identical": int((~wrong.any(axis=(1, 2, 3))).sum()),
        "near an edge": int((wrong & near).sum()),
        "elsewhere": int((wrong & ~near).sum()),
        "fast black, pygame white": int((wrong & (fast == 0)).sum()),
        "fast white, pygame black": int((wrong & (fast == 1)).sum()),
    }


DOWNSAMPLES = (2, 4, 8)  # the paper's cnn-dqn, cnn-dqn-stack and cnn-ppo, pixel-ppo


def render_section(frames: int, random_states: int, trajectory_states: int, chunk: int = 500) -> None:
    """Section 4: the fast renderer's speed and its agreement with pygame's frames."""
    states = visited_states(frames)
    render_speed(states[:100], 2, rounds=1)  # warm-up: pygame's first frames, numpy's first calls
    for downsample in DOWNSAMPLES:
        cost = render_speed(states, downsample)
        base = cost.pop("pygame")
        rates = ", ".join(f"{name} {1 / c:.0f} ({base / c:.1f}x)" for name, c in cost.items())
        print(f"downsample {downsample}: frames/s render()+PixelObservation {1 / base:.0f}; fast: {rates}")
    rng = np.random.default_rng(0)
    box = np.zeros((random_states, 4))
    box[:, 0], box[:, 2] = rng.uniform(-2.4, 2.4, random_states), rng.uniform(-0.2095, 0.2095, random_states)
    for name, sample in (("random states", box), ("trajectory states", visited_states(trajectory_states, 1))):
        totals: dict[int, Counter[str]] = {downsample: Counter() for downsample in DOWNSAMPLES}
        for first in range(0, len(sample), chunk):  # full frames are 240 kB each: a chunk at a time
            drawn = pygame_frames(sample[first : first + chunk])
            for downsample, total in totals.items():
                total.update(mismatches(sample[first : first + chunk], drawn, downsample))
        for downsample, t in totals.items():
            print(
                f"agreement, {t['frames']} {name}, downsample {downsample}: "
                f"{100 * (1 - t['wrong'] / t['pixels']):.4f}% of {t['pixels']} pixels ({t['wrong']} differ), "
                f"{t['frames identical']} of {t['frames']} frames identical; mismatches within 1 pixel of "
                f"an edge {t['near an edge']}, elsewhere {t['elsewhere']} (fast black/pygame white "
                f"{t['fast black, pygame white']}, fast white/pygame black {t['fast white, pygame black']})",
                flush=True,
            )


SECTIONS = ("preprocessing", "cells", "cnn", "agents", "render", "test")


def test_section(episodes: int, threads: int) -> None:
    """Section 5: the cnn-dqn greedy test, one episode at a time against test.batch episodes at once."""
    import dataclasses

    from harness.config.experiment import load_experiment
    from harness.envs.episodes import held_out_seeds, run_episodes
    from harness.envs.make import make_vec_env
    from harness.training.build import build_model

    th.set_num_threads(threads)
    config = load_experiment("cnn-dqn")
    model = build_model(config, make_vec_env(config, 0), 0)
    seeds = held_out_seeds(episodes)
    rates: dict[int, list[float]] = {1: [], config.test_batch: []}
    scores: dict[int, list[int]] = {}
    for _ in range(2):
        for batch in rates:
            start = time.perf_counter()
            scores[batch] = run_episodes(model, dataclasses.replace(config, test_batch=batch), seeds)
            rates[batch].append(sum(scores[batch]) / (time.perf_counter() - start))
    one, many = medians(rates).values()
    print(f"cnn-dqn greedy test, {episodes} episodes ({sum(scores[1])} frames), {threads} threads:")
    print(
        f"  test.batch 1: {one:.1f} frames/s; test.batch {config.test_batch}: {many:.1f} frames/s "
        f"({many / one:.2f}x)"
    )
    print(f"  same scores: {scores[1] == scores[config.test_batch]}")


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument(
        "--frames", type=int, default=1000, help="frames for the preprocessing and render benches"
    )
    parser.add_argument("--steps", type=int, default=5, help="timed CNN gradient steps per variant")
    parser.add_argument("--agent-steps", type=int, default=4096, help="env steps per pixel agent")
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="torch threads")
    parser.add_argument("--states", type=int, default=10_000, help="random states for the render agreement")
    parser.add_argument("--trajectory-states", type=int, default=2000, help="visited states, the same check")
    parser.add_argument("--test-episodes", type=int, default=100, help="greedy test episodes (section 5)")
    parser.add_argument("--only", choices=SECTIONS, help="run one section")
    args = parser.parse_args()
    run = set(SECTIONS) if args.only is None else {args.only}

    if "preprocessing" in run:
        preprocessing_section(args.frames)
    if "cells" in run or "cnn" in run:
        dirty_share(1000)
    if "cnn" in run:
        cnn_section(args.steps, args.threads)
    if "agents" in run:
        for experiment in ("cnn-dqn-stack", "cnn-ppo"):
            rate = training_steps_per_s(experiment, args.agent_steps, args.threads)
            print(f"{experiment}: {rate:.1f} env steps/s while training ({args.threads} threads)", flush=True)
    if "render" in run:
        render_section(args.frames, args.states, args.trajectory_states)
    if "test" in run:
        test_section(args.test_episodes, args.threads)


if __name__ == "__main__":
    main()
