"""Each speed technique against the library option it replaces, on the job it serves, in one run.

A job is one experiment trained for a fixed number of env steps (stop rules off) through
``harness.training.train`` as ``make reproduce`` runs it (episodes.csv, TensorBoard, model.zip), one
torch thread. Its sides differ only in ``HARNESS_SPEED_OFF`` (custom_policies.speed: a technique
named there hands its work back to the library) and in the library's own options: torch's
``foreach`` or ``fused`` optimizer kernels, ``torch.compile`` (``algo.compile``). ``sb3`` is plain
Stable-Baselines3's DQN on the same settings (bench_dqn's side). Each measurement is a fresh
process; the sides alternate (ABBA) over ``--rounds``; the table gives each side's median seconds
per 1,000 env steps and its ratio to the default (``all on``): above 1 the library option is slower.

Run: .venv/bin/python -m bench.bench_library --rounds 3   (about 25 min on 2 cores, alone)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.common import ROOT, alternate, medians, ratios

# job -> (experiment, env steps, extra overrides)
JOBS = {
    "dqn": ("ddqn-initial", 6000, ("budget.episodes=null", "budget.stop_score=null")),
    "dqn-zoo": ("dqn-zoo", 12000, ()),
    "qrdqn-zoo": ("qrdqn-zoo", 12000, ()),
    "ppo": ("ppo", 12000, ()),
    "ppo-zoo": ("ppo-zoo", 16000, ()),
    "dqn-zoo-full": ("dqn-zoo", 50000, ()),  # the row's own budget: denormals build up over a run
    "qrdqn-zoo-full": ("qrdqn-zoo", 50000, ()),
}
# side -> (HARNESS_SPEED_OFF, overrides); a job runs the sides that apply to it
SIDES: dict[str, tuple[str, tuple[str, ...]]] = {
    "all on": ("", ()),
    "flat off": ("flat", ()),
    "flat off, foreach": ("flat", ("policy.optimizer_kwargs.foreach=true",)),
    "flat off, fused": ("flat", ("policy.optimizer_kwargs.fused=true",)),
    "written off": ("written", ()),
    "lean off": ("lean", ()),
    "flush off": ("", ("algo.flush_denormal=false",)),
    "all off": ("all", ()),
    "all off, foreach": ("all", ("policy.optimizer_kwargs.foreach=true",)),
    "all off, compile": ("all", ("algo.compile=true",)),
    "sb3": ("all", ()),
}
JOB_SIDES = {
    "dqn": [
        "all on",
        "flat off",
        "flat off, foreach",
        "written off",
        "lean off",
        "flush off",
        "all off",
        "all off, compile",
        "sb3",
    ],
    "dqn-zoo": [
        "all on",
        "flat off",
        "flat off, fused",
        "written off",
        "lean off",
        "flush off",
        "all off",
        "all off, compile",
    ],
    "qrdqn-zoo": ["all on", "flat off", "flat off, fused", "written off", "lean off", "flush off", "all off"],
    "ppo": ["all on", "flat off", "flat off, fused", "written off", "lean off", "all off"],
    "ppo-zoo": ["all on", "flat off", "flat off, fused", "written off", "lean off", "all off"],
    "dqn-zoo-full": ["all on", "flush off"],
    "qrdqn-zoo-full": ["all on", "flush off"],
}


def measure(job: str, side: str, seed: int) -> float:
    """In this process: the job's training on ``side``, seconds per 1,000 env steps."""
    import torch as th

    th.set_num_threads(1)
    experiment, steps, extra = JOBS[job]
    if side == "sb3":
        from bench.bench_dqn import sb3_rate

        return 1000 / sb3_rate(steps, seed)
    from harness.config.experiment import load_experiment
    from harness.training.train import train

    overrides = [*extra, f"budget.timesteps={steps}", *SIDES[side][1]]  # extra: an episode budget's off
    config = load_experiment(experiment, overrides)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        train(config, seed, Path(tmp) / "run", progress_bar=False)
        return (time.perf_counter() - start) * 1000 / steps


def run_side(job: str, side: str, seed: int) -> float:
    """A fresh process measures ``side`` of ``job``, with its ``HARNESS_SPEED_OFF``."""
    env = {**os.environ, "HARNESS_SPEED_OFF": SIDES[side][0], "SDL_VIDEODRIVER": "dummy"}
    command = [sys.executable, "-m", "bench.bench_library", "--measure", job, side, "--seed", str(seed)]
    done = subprocess.run(command, env=env, cwd=ROOT, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{job} / {side} failed:\n{done.stderr[-2000:]}")
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    parser.add_argument(
        "--jobs",
        nargs="+",
        choices=tuple(JOBS),
        default=list(JOBS)[:5],
        help="jobs to time (default: the first five)",
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed of every side (default 0)")
    parser.add_argument("--sides", nargs="+", choices=tuple(SIDES), help="only these sides (with 'all on')")
    parser.add_argument("--measure", nargs=2, metavar=("JOB", "SIDE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(measure(*args.measure, args.seed))
        return
    for job in args.jobs:
        experiment, steps, _ = JOBS[job]
        chosen = [s for s in JOB_SIDES[job] if not args.sides or s in args.sides or s == "all on"]
        sides = {side: (lambda s=side, j=job: run_side(j, s, args.seed)) for side in chosen}

        def each(round_: int, side: str, value: float, job: str = job) -> None:
            print(f"  {job} round {round_ + 1} {side}: {value:.3f} s", flush=True)

        times = alternate(sides, args.rounds, each=each)
        middle = medians(times)
        versus = ratios(middle, "all on")
        what = f"{experiment}, {steps} env steps, seed {args.seed}, one torch thread, {args.rounds} rounds"
        print(f"{job} ({what}):")
        print(f"  {'side':<20} {'s / 1000 steps':>14} {'/ all on':>9}   rounds")
        for side in chosen:
            rounds = " ".join(f"{value:.3f}" for value in times[side])
            print(f"  {side:<20} {middle[side]:>14.3f} {versus[side]:>9.3f}   {rounds}", flush=True)


if __name__ == "__main__":
    main()
