"""``python -m harness.experiments``: list the experiments with a one-line description each."""

from __future__ import annotations

import sys

from harness.config.experiment import list_experiments, load_experiment
from harness.core.cli import ArgumentParser, run_cli
from harness.core.errors import HarnessError


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.experiments", description=__doc__)
    parser.parse_args(argv)
    names = list_experiments()
    width = max(map(len, names))
    for name in names:
        try:
            config = load_experiment(name)
        except HarnessError as error:  # e.g. a task whose package is not installed
            print(f"{name:<{width}}  unavailable: {str(error).split(': ', 1)[-1]}")
            continue
        paper = f"  [paper: {config.paper_score}]" if config.paper_score is not None else ""
        print(
            f"{name:<{width}}  {config.env.id:<14}  {config.group:<10}  {config.method:<12}  "
            f"{config.description}{paper}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.experiments", main))
