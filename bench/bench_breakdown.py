"""Where an env step's time goes while ddqn-initial trains: this tree against an earlier commit.

Times, per env step (averaged over the run's env steps, learning_starts included), the three parts
of SB3's off-policy loop: train() (the gradient steps), collect_rollouts() (the env step, action
choice, replay add, callbacks, logging) and within it _sample_action() (epsilon-greedy and the
Q-network's forward pass); the rest is learn()'s own loop. Each tree runs in a fresh process with
one torch thread, alternating, --rounds times; medians are printed.
Run: .venv/bin/python -m bench.bench_breakdown --steps 6000 --rounds 3
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import subprocess
import sys
from pathlib import Path

from bench.common import BEFORE_SPEED_WORK, ROOT, alternate, checkout, medians

MEASURE = r"""
import collections, json, sys, tempfile, time
from pathlib import Path
import torch as th
th.set_num_threads(1)
try:
    from harness.config.experiment import load_experiment
    from harness.training.train import train
except ModuleNotFoundError:  # a tree from before harness's sub-packages
    from harness.config import load_experiment
    from harness.train import train
from custom_policies.dqn.dqn import PaperDQN
spent = collections.defaultdict(float)
def timed(name):
    original = getattr(PaperDQN, name)
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent[name] += time.perf_counter() - start
    setattr(PaperDQN, name, wrapper)
for name in ("train", "collect_rollouts", "_sample_action"):
    timed(name)
steps = int(sys.argv[1])
budget = ["budget.episodes=null", f"budget.timesteps={steps}", "budget.stop_score=null"]
config = load_experiment("ddqn-initial", budget)
with tempfile.TemporaryDirectory() as tmp:
    start = time.perf_counter()
    train(config, 0, Path(tmp) / "run", progress_bar=False)
    total = time.perf_counter() - start
print(json.dumps({"total": total, **spent}))
"""


def measure(tree: Path, steps: int) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, str(steps)],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"measurement failed in {tree}:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument(
        "--baseline", default=BEFORE_SPEED_WORK, help=f"commit to compare (default {BEFORE_SPEED_WORK})"
    )
    parser.add_argument("--steps", type=int, default=6000, help="env steps per run (default 6000)")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each tree, alternating (default 3)")
    args = parser.parse_args()
    with checkout(args.baseline) as baseline:
        trees = {"this tree": ROOT, args.baseline: baseline}
        sides = {label: functools.partial(measure, tree, args.steps) for label, tree in trees.items()}
        results = alternate(sides, args.rounds)
    print(f"ms per env step, ddqn-initial, {args.steps} steps (median of {args.rounds}), one torch thread:")
    print(f"  {'tree':<10} {'total':>7} {'train':>7} {'collect':>8} {'(action)':>9} {'other':>7}")
    for label, runs in results.items():
        middle = medians({key: [r[key] for r in runs] for key in runs[0]})
        part = {key: value * 1e3 / args.steps for key, value in middle.items()}
        other = part["total"] - part["train"] - part["collect_rollouts"]
        print(
            f"  {label:<10} {part['total']:7.3f} {part['train']:7.3f} {part['collect_rollouts']:8.3f} "
            f"{part['_sample_action']:9.3f} {other:7.3f}"
        )


if __name__ == "__main__":
    main()
