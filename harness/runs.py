"""``python -m harness.runs [RUNS_DIR]``: every run folder in one table, from its files alone.

Columns: experiment, seed, task (the env id), status (done, trained (not yet tested), running, killed
(status still running, its process gone), failed, damaged), training episodes and env steps so far, test
mean, solved (the test mean reaches the task's reward_threshold: 475 on CartPole-v1, -100 on
Acrobot-v1, 200 on LunarLander-v3), training wall seconds and the folder. ``--compare A B`` prints two
experiments' per-seed test means side by side, with the mean difference (B - A) over the seeds both
have and its 95% bootstrap CI.
No torch import: it reads files only.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from harness.core.cli import ArgumentParser, run_cli
from harness.runfolder.status import RUNS_DIR
from harness.runfolder.table import STATUSES, compare, table


def _format(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "(no runs)"
    return frame.to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.1f}")


def parser() -> ArgumentParser:
    parser = ArgumentParser(prog="python -m harness.runs", description=__doc__)
    parser.add_argument(
        "runs_dir", nargs="?", type=Path, default=RUNS_DIR, help="run folders (default runs/)"
    )
    parser.add_argument("--experiment", help="only this experiment")
    parser.add_argument("--status", choices=STATUSES, help="only runs with this status")
    parser.add_argument("--compare", nargs=2, metavar=("A", "B"), help="per-seed test means of A and B")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.compare:
        side, summary = compare(args.runs_dir, *args.compare)
        print(_format(side.reset_index()))
        print(
            f"{args.compare[1]} - {args.compare[0]} over {summary['seeds']} shared seeds: "
            f"{summary['difference']:.1f} [95% CI {summary['ci_low']:.1f}, {summary['ci_high']:.1f}]"
        )
        return 0
    print(_format(table(args.runs_dir, args.experiment, args.status)))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.runs", main))
