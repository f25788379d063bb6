"""How often does an evaluation stop fire on a policy that then fails the 100-episode test?

Trains an experiment (default dqn-zoo: rl-zoo3's DQN settings, SB3's DQN) on seeds 0..N-1 under
each stop rule, through ``make reproduce``'s runner (train, then the 100 held-out test episodes),
and prints per run: whether the stop fired, at which step, and the test mean. A run is "fooled"
when the stop fired and the test mean is below 475 (gymnasium's threshold for CartPole-v1).
Rules: ``1x10``: stop at the first evaluation whose 10 episodes average 500;
``3x10``: three such evaluations in a row (``consecutive: 3``).
Run: .venv/bin/python -m bench.bench_stop_rule --seeds 5
"""

from __future__ import annotations

import argparse
import csv
import tempfile
from pathlib import Path

from harness.config.experiment import load_experiment
from harness.core.stats import SOLVED
from harness.execution.reproduce import ReproduceSettings, run
from harness.runfolder.data import read_test

RULES = {
    "1x10": "{every: 1000, episodes: 10, score: 500}",
    "3x10": "{every: 1000, episodes: 10, score: 500, consecutive: 3}",
}


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--experiment", default="dqn-zoo", help="the experiment (default dqn-zoo)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    parser.add_argument(
        "--runs-dir", type=Path, help="keep the run folders here (default: a temporary folder)"
    )
    args = parser.parse_args()
    budget = load_experiment(args.experiment).budget.timesteps
    with tempfile.TemporaryDirectory() as tmp:
        base = args.runs_dir or Path(tmp)
        table = []
        for rule, value in RULES.items():
            runs = base / rule
            settings = ReproduceSettings(
                seeds=args.seeds,
                only=(args.experiment,),
                runs_dir=runs,
                results_dir=base / f"results-{rule}",
                progress=False,
                overrides=(f"budget.eval_stop={value}",),
            )
            run(settings)
            for seed in range(args.seeds):
                folder = runs / args.experiment / f"seed-{seed}"
                with open(folder / "evaluations.csv", newline="") as handle:
                    evaluations = list(csv.DictReader(handle))
                last = int(float(evaluations[-1]["timesteps"])) if evaluations else 0
                fired = bool(evaluations) and float(evaluations[-1]["mean"]) >= 500 and last < (budget or 0)
                test = read_test(folder / "test.json")["mean"]
                table.append((rule, seed, fired, last, test))
    print(f"{args.experiment}, seeds 0-{args.seeds - 1}: stop rule, seed, fired at step, test mean")
    for rule, seed, fired, last, test in table:
        where = f"fired at {last}" if fired else "never fired"
        flag = "  FOOLED" if fired and test < SOLVED else ""
        print(f"  {rule} seed {seed}: {where:<16} test {test:6.1f}{flag}")
    for rule in RULES:
        rows = [r for r in table if r[0] == rule]
        fooled = sum(r[2] and r[4] < SOLVED for r in rows)
        fired = sum(r[2] for r in rows)
        solved = sum(r[4] >= SOLVED for r in rows)
        print(
            f"{rule}: fired on {fired}/{len(rows)} seeds, fooled {fooled} of those, "
            f"seeds >= {SOLVED:g}: {solved}/{len(rows)}"
        )


if __name__ == "__main__":
    main()
