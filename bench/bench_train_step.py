"""One experiment's gradient step, timed: what a run's training costs before it is started.

The experiment's model is built as ``harness.train`` builds it, on one torch thread, its replay buffer
(or first rollout) filled by ``learn(fill)`` with ``learning_starts`` lowered to ``fill``, then
``model.train`` runs ``--steps`` gradient steps, timed. The line gives ms a step, and the minutes that
one gradient step per env step after learning_starts (``gradient_steps: -1`` with one env) would
take over the budget.
Run: .venv/bin/python -m bench.bench_train_step qrdqn-zoo-lunarlander --steps 200
"""

from __future__ import annotations

import argparse
import sys
import time

import torch as th

from harness.config.experiment import load_experiment
from harness.envs.make import make_vec_env
from harness.training.build import build_model


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.bench_train_step", description=__doc__)
    parser.add_argument("experiment", help="an off-policy experiment (DQN family, QR-DQN)")
    parser.add_argument("--steps", type=int, default=200, help="gradient steps timed (default 200)")
    parser.add_argument("--fill", type=int, default=1024, help="env steps before the timing (default 1024)")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    config = load_experiment(args.experiment)
    starts = int(config.algo.get("learning_starts", 0))
    config = load_experiment(args.experiment, [f"algo.learning_starts={min(starts, args.fill - 1)}"])
    model = build_model(config, make_vec_env(config, 0), 0)
    model.learn(args.fill)
    batch = int(config.algo["batch_size"])
    begin = time.perf_counter()
    model.train(gradient_steps=args.steps, batch_size=batch)  # type: ignore[attr-defined]
    per_step = (time.perf_counter() - begin) / args.steps
    total = int(config.budget.timesteps or 0) - starts
    print(
        f"{args.experiment}: {1000 * per_step:.1f} ms a gradient step (batch {batch}, one thread); "
        f"{total:,} steps after learning_starts = {total * per_step / 60:.0f} min"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
