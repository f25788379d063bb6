"""FlatAdam against torch's Adam on the networks of SB3's and sb3-contrib's rows, as their loops call it.

SB3's algorithms call ``zero_grad()`` (the gradients dropped), run a backward (fresh gradients),
then ``step()``. This bench repeats that cycle on the parameters of each experiment's real policy,
built by the harness: fresh gradient tensors, then one optimizer step, with FlatAdam (which copies
the fresh gradients into its flat buffer, then updates every tensor at once) and with torch's Adam
(tensor by tensor), alternating the sides over ``--rounds`` rounds in this one process, one torch
thread. Prints microseconds a step (median over the rounds) and the ratio FlatAdam / torch. The
backward itself is not timed: it is the same on both sides.
Run: .venv/bin/python bench/bench_flat_adam.py
"""

from __future__ import annotations

import argparse
import os
import statistics

import torch as th
from bench_step_parts import per_call

from custom_policies.optimizers import FlatAdam
from harness.build import build_model
from harness.config import load_experiment
from harness.envs import make_vec_env


def shapes_of(experiment: str) -> tuple[list[tuple[int, ...]], dict[str, float]]:
    """The shapes of the parameters ``experiment``'s optimizer steps, and its settings."""
    config = load_experiment(experiment)
    model = build_model(config, make_vec_env(config, 0), seed=0)
    optimizer = model.policy.optimizer
    group = optimizer.param_groups[0]
    settings = {"lr": float(group["lr"]), "eps": float(group["eps"])}
    return [tuple(p.shape) for p in group["params"]], settings


def per_step(
    optimizer_class: type[th.optim.Optimizer],
    shapes: list[tuple[int, ...]],
    settings: dict[str, float],
    steps: int,
) -> float:
    """Microseconds a zero_grad / fresh gradients / step cycle."""
    generator = th.Generator().manual_seed(0)
    params = [th.nn.Parameter(th.randn(*s, generator=generator)) for s in shapes]
    grads = [th.randn(*s, generator=generator) for s in shapes]
    optimizer = optimizer_class(params, **settings)

    def cycle() -> None:
        optimizer.zero_grad()
        for param, grad in zip(params, grads, strict=True):
            param.grad = grad.clone()  # what a backward after SB3's zero_grad() leaves
        optimizer.step()

    return per_call(cycle, steps)


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--only", nargs="+", default=["ppo-sb3", "ppo-zoo", "dqn-zoo", "qrdqn-zoo"])
    parser.add_argument("--steps", type=int, default=1000, help="optimizer steps a side a round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    th.set_num_threads(1)
    header = ("experiment", "tensors", "params", "FlatAdam us", "torch us", "ratio")
    print("{:12s} {:>7s} {:>8s} {:>11s} {:>9s} {:>6s}".format(*header))
    for experiment in args.only:
        shapes, settings = shapes_of(experiment)
        times: dict[str, list[float]] = {"flat": [], "torch": []}
        for round_ in range(args.rounds):
            sides = [("flat", FlatAdam), ("torch", th.optim.Adam)]
            for name, optimizer_class in sides if round_ % 2 == 0 else sides[::-1]:
                times[name].append(per_step(optimizer_class, shapes, settings, args.steps))
        flat, torchs = statistics.median(times["flat"]), statistics.median(times["torch"])
        count = sum(th.Size(s).numel() for s in shapes)
        print(f"{experiment:12s} {len(shapes):7d} {count:8d} {flat:11.1f} {torchs:9.1f} {flat / torchs:6.3f}")


if __name__ == "__main__":
    main()
