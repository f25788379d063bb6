"""``python -m harness.reproduce`` (``make reproduce``): every experiment x seeds, resumable, then the report.

The matrix is every experiment of ``--task``'s tasks (default cartpole: the paper's) whose YAML says
``group: paper``, ``comparison``, ``zoo`` or ``tuned``. Runs
go through ``--jobs`` worker processes (default: the number of cores), each with cores/jobs torch
threads, longest first. Each run is trained, then tested on 100 held-out seeds (a video for seed
0). Finished runs are skipped on a re-run; Ctrl-C marks the interrupted runs failed, and a killed
run (status still ``running``) is restarted by the next run. Finally ``harness.report`` builds
results/ from the run folders.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from harness.core.cli import ArgumentParser, exit_status, run_cli, stop_on_sigterm
from harness.core.tasks import TASKS
from harness.execution.reproduce import ReproduceSettings, run


def parser() -> ArgumentParser:
    parser = ArgumentParser(prog="python -m harness.reproduce", description=__doc__)
    parser.add_argument("--seeds", type=int, default=5, help="seeds per state-based experiment (default 5)")
    parser.add_argument(
        "--pixel-seeds",
        type=int,
        default=1,
        help="seeds per pixel experiment, cnn-dqn and pixel-ppo (default 1: one cnn-dqn run costs ~46 min of "
        "one core here)",
    )
    parser.add_argument("--only", nargs="+", default=(), metavar="EXP", help="just these experiments")
    parser.add_argument(
        "--task",
        default="cartpole",
        choices=(*TASKS, "all"),
        help="whose matrix: cartpole (default, the paper's), acrobot (Acrobot-v1), lunarlander "
        "(LunarLander-v3) or all",
    )
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: cores)"
    )
    parser.add_argument("--quick", action="store_true", help="tiny budgets: the whole pipeline in minutes")
    parser.add_argument(
        "--runs-dir", type=Path, help="run folders (default runs/, or runs-quick/ with --quick)"
    )
    parser.add_argument("--results-dir", type=Path, help="report folder (default results/, results-quick/)")
    parser.add_argument(
        "--device", default="cpu", help="torch device: cpu (default), cuda, or auto (CUDA if present)"
    )
    parser.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress bar")
    parser.add_overrides(
        "override a config key in every experiment run, e.g. --only dqn-v2 --set algo.compile=true "
        "(repeatable; give a new --runs-dir, since finished runs are kept)"
    )
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run every job as a task on this Ray cluster (auto, HOST:PORT or ray://HOST:PORT; "
        "pip install -e .[cluster])",
    )
    parser.add_argument(
        "--ray-cpus", type=int, default=1, help="CPUs each run's Ray task asks for (default 1)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = vars(parser().parse_args(argv))
    settings = ReproduceSettings(
        **{**args, "only": tuple(args["only"]), "overrides": tuple(args["overrides"])}
    )
    stop_on_sigterm()
    try:
        outcome = run(settings)
    except KeyboardInterrupt as stop:
        print(
            "interrupted: the runs in progress are marked failed; re-run the same command to resume",
            file=sys.stderr,
        )
        return exit_status(stop)
    columns = ["experiment", "paper_score", "seeds", "mean", "ci_low", "ci_high"]
    print(f"{outcome.summary[columns].to_string(index=False)}\nreport: {settings.results / 'RESULTS.md'}")
    if outcome.failures:
        print("failed runs (see their status files):\n  " + "\n  ".join(outcome.failures), file=sys.stderr)
    return 1 if outcome.failures else 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.reproduce", main))
