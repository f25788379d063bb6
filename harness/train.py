"""``python -m harness.train EXPERIMENT``: train one seed of an experiment into its run folder."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import torch as th

from harness.config.experiment import load_experiment
from harness.core.cli import ArgumentParser, run_cli
from harness.core.errors import HarnessError
from harness.runfolder.status import default_run_dir
from harness.training.train import train


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.train", description=__doc__)
    parser.add_argument(
        "experiment", help="an experiment name (python -m harness.experiments) or a YAML path"
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--run-dir", type=Path, help="output folder (default runs/EXPERIMENT/seed-N)")
    parser.add_overrides("override a config key, e.g. --set algo.learning_rate=1e-3 (repeatable)")
    parser.add_argument(
        "--force",
        action="store_true",
        help="train again over a finished run, or beside other files in a non-empty folder",
    )
    parser.add_argument("--no-test", action="store_true", help="skip the test episodes after training")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--device", default="cpu", help="torch device: cpu (default), cuda or auto")
    parser.add_argument("--threads", type=int, help="torch CPU threads (default: torch's choice)")
    args = parser.parse_args(argv)
    config = load_experiment(args.experiment, args.overrides)
    if args.threads is not None:
        if args.threads < 1:
            raise HarnessError(f"--threads must be at least 1, got {args.threads}")
        th.set_num_threads(args.threads)
    run_dir = args.run_dir or default_run_dir(config.name, args.seed)
    start = time.perf_counter()
    train(config, args.seed, run_dir, force=args.force, progress_bar=not args.no_progress, device=args.device)
    wall = time.perf_counter() - start
    print(f"{config.name} seed {args.seed}: trained in {wall:.1f} s -> {run_dir}")
    if not args.no_test:
        from harness.training.evaluate import describe, evaluate

        print(f"test: {describe(evaluate(run_dir, device=args.device))}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.train", main))
