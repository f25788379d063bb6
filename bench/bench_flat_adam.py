"""FlatAdam against torch's Adam on the networks of SB3's and sb3-contrib's rows, as their loops call it.

SB3's algorithms call ``zero_grad()`` (the gradients dropped), run a backward (fresh gradients),
then ``step()``. This bench repeats that cycle on the parameters of each experiment's real policy,
built by the harness: fresh gradient tensors, then one optimizer step, with FlatAdam (which copies
the fresh gradients into its flat buffer, then updates every tensor at once) and with torch's Adam
(tensor by tensor), alternating the sides over ``--rounds`` rounds in this one process, one torch
thread. Prints microseconds a step (median over the rounds) and the ratio FlatAdam / torch. The
backward itself is not timed: it is the same on both sides.
Run: .venv/bin/python -m bench.bench_flat_adam
"""

from __future__ import annotations

import argparse
import functools
import os

import torch as th

from bench.common import alternate, medians, per_call
from custom_policies.speed.adam import FlatAdam
from harness.config.experiment import load_experiment
from harness.envs.make import make_vec_env
from harness.training.build import build_model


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
        sides: dict[str, type[th.optim.Optimizer]] = {"flat": FlatAdam, "torch": th.optim.Adam}
        times = alternate(
            {
                name: functools.partial(per_step, cls, shapes, settings, args.steps)
                for name, cls in sides.items()
            },
            args.rounds,
        )
        middle = medians(times)
        flat, torchs = middle["flat"], middle["torch"]
        count = sum(th.Size(s).numel() for s in shapes)
        print(f"{experiment:12s} {len(shapes):7d} {count:8d} {flat:11.1f} {torchs:9.1f} {flat / torchs:6.3f}")


if __name__ == "__main__":
    main()
