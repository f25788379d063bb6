"""Env steps/s of the harness's DQN (ddqn-initial, all paper metrics on) against plain SB3 and SBX DQN.

All train the paper network (4-512-256-64-2, ReLU), train_freq 1, batch 32, buffer 2000, RMSprop
(alpha 0.95, eps 0.01), learning_starts 999, on the same number of env steps, one torch thread.
Each measurement runs in a fresh process (so compile caches, allocator settings and imports of one
side never help the other), the sides alternate, several rounds; the median of each side is shown
with its ratio to SB3's. The harness rows count everything a run pays: torch.compile (from its
disk cache after the warm-up), episodes.csv, TensorBoard events, model.zip.

Rows:
- harness: ddqn-initial as `make reproduce` runs it (eager: the written-out dense backward);
- harness compile: the same with algo.compile=true (torch.compile, its per-process compile included);
- sb3: stable_baselines3.DQN, MlpPolicy, same settings (TensorBoard log and model.zip, as a run);
- sbx: SBX's DQN (JAX), same settings, from the bench-only install in .bench-extra/ (`make
  bench-extra`); skipped, with a message, where that install is missing.
Goal: harness >= 2.0x SB3 and >= 1.7x SBX.
Run: make bench   (or .venv/bin/python -m bench.bench_dqn --steps 6000 --rounds 3)
"""

from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from bench.common import ROOT, alternate, medians, ratios

BENCH_EXTRA = ROOT / ".bench-extra"  # sbx-rl, jax, flax, optax: never in the main install
SETTINGS = {
    "learning_rate": 2.5e-4,
    "buffer_size": 2000,
    "learning_starts": 999,
    "batch_size": 32,
    "gamma": 0.95,
    "train_freq": 1,
    "gradient_steps": 1,
    "target_update_interval": 500,
}
SIDES = ("harness", "harness compile", "sb3", "sbx")


def harness_rate(steps: int, seed: int, compile_step: bool) -> float:
    from harness.config.experiment import load_experiment
    from harness.training.train import train

    overrides = ["budget.episodes=null", f"budget.timesteps={steps}", "budget.stop_score=null"]
    config = load_experiment("ddqn-initial", [*overrides, f"algo.compile={str(compile_step).lower()}"])
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        train(config, seed, Path(tmp) / "run", progress_bar=False)  # episodes.csv, events, model.zip
        return steps / (time.perf_counter() - start)


def sb3_rate(steps: int, seed: int) -> float:
    import torch as th
    from stable_baselines3 import DQN
    from stable_baselines3.common.logger import configure

    from harness.config.experiment import load_experiment
    from harness.envs.make import make_vec_env

    env = make_vec_env(load_experiment("ddqn-initial"), seed)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        kwargs = {"optimizer_class": th.optim.RMSprop, "optimizer_kwargs": {"alpha": 0.95, "eps": 0.01}}
        policy_kwargs = {"net_arch": [512, 256, 64], **kwargs}
        model = DQN("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs=policy_kwargs, **SETTINGS)
        model.set_logger(configure(tmp, ["tensorboard"]))
        model.learn(steps)
        model.save(Path(tmp) / "model.zip")
        return steps / (time.perf_counter() - start)


def sbx_rate(steps: int, seed: int) -> float:
    import optax
    from sbx import DQN
    from stable_baselines3.common.logger import configure

    from harness.config.experiment import load_experiment
    from harness.envs.make import make_vec_env

    env = make_vec_env(load_experiment("ddqn-initial"), seed)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        policy_kwargs = {
            "net_arch": [512, 256, 64],
            "optimizer_class": optax.rmsprop,
            "optimizer_kwargs": {"decay": 0.95, "eps": 0.01},
        }
        model = DQN("MlpPolicy", env, seed=seed, policy_kwargs=policy_kwargs, **SETTINGS)
        model.set_logger(configure(tmp, ["tensorboard"]))
        model.learn(steps)
        model.save(Path(tmp) / "model.zip")
        return steps / (time.perf_counter() - start)


def measure(side: str, steps: int, seed: int) -> float:
    """In this process: one run of ``side``'s training, its env steps per second."""
    import torch as th

    th.set_num_threads(1)
    if side == "sb3":
        return sb3_rate(steps, seed)
    if side == "sbx":
        return sbx_rate(steps, seed)
    return harness_rate(steps, seed, compile_step=side == "harness compile")


def sbx_missing() -> str | None:
    """Why the SBX row cannot run here, or None."""
    if not (BENCH_EXTRA / "sbx").is_dir():
        return (
            f"SBX row skipped: the bench-only install is missing ({BENCH_EXTRA.name}/); run make bench-extra"
        )
    return None


def run_side(side: str, steps: int, seed: int) -> float:
    """A fresh process measures ``side`` (SBX's with the bench-only install on its path)."""
    env = dict(os.environ)
    if side == "sbx":
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(BENCH_EXTRA), env.get("PYTHONPATH")]))
        env.setdefault("JAX_PLATFORMS", "cpu")
        env.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    command = [sys.executable, "-m", "bench.bench_dqn", "--measure", side, "--steps", str(steps)]
    command += ["--seed", str(seed)]
    done = subprocess.run(command, env=env, cwd=ROOT, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{side} measurement failed:\n{done.stderr[-2000:]}")
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--steps", type=int, default=6000, help="env steps per measurement (default 6000)")
    parser.add_argument("--rounds", type=int, default=3, help="measurements of each side, alternating")
    parser.add_argument("--sides", nargs="+", choices=SIDES, default=list(SIDES), help="which rows to run")
    parser.add_argument("--measure", choices=SIDES, help=argparse.SUPPRESS)
    parser.add_argument("--seed", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(measure(args.measure, args.steps, args.seed))
        return
    sides = list(args.sides)
    if "sbx" in sides and (why := sbx_missing()):
        print(why)
        sides.remove("sbx")
    for side in sides:  # warm-up: the compile cache, the OS file cache, JAX's first-call costs
        run_side(side, 1500, seed=99)

    def measured(side: str) -> Callable[[], float]:
        seeds = itertools.count()  # a side's measurement k runs in round k, with seed k
        return lambda: run_side(side, args.steps, seed=next(seeds))

    def show(round_: int, side: str, rate: float) -> None:
        print(f"round {round_}: {side:<13} {rate:7.1f} steps/s", flush=True)

    rates = alternate({side: measured(side) for side in sides}, args.rounds, each=show)
    middle = medians(rates)
    over = {base: ratios(middle, base) for base in ("sb3", "sbx") if base in middle}
    print(f"median env steps/s over {args.rounds} rounds of {args.steps} steps, one torch thread:")
    for side, median in middle.items():
        shown = [f"{over[base][side]:.3f}x {base}" for base in over]
        print(f"  {side:<13} {median:7.1f}   {', '.join(shown)}")
    print("goals: harness >= 2.0x sb3, >= 1.7x sbx")


if __name__ == "__main__":
    main()
