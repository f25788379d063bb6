"""``python -m harness.report [RUNS_DIR]``: tables and figures in results/ from the run folders alone."""

from __future__ import annotations

import sys
from pathlib import Path

from harness.core.cli import ArgumentParser, run_cli
from harness.reporting.report import RESULTS_DIR, report
from harness.runfolder.status import RUNS_DIR


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.report", description=__doc__)
    parser.add_argument(
        "runs_dir", nargs="?", type=Path, default=RUNS_DIR, help="run folders (default runs/)"
    )
    parser.add_argument("--out", type=Path, default=RESULTS_DIR, help="output folder (default results/)")
    args = parser.parse_args(argv)
    summary = report(args.runs_dir, args.out)
    print(
        summary[
            ["experiment", "task", "paper_score", "seeds", "mean", "ci_low", "ci_high", "solved"]
        ].to_string(index=False)
    )
    print(f"wrote {args.out / 'RESULTS.md'}, {args.out / 'summary.csv'} and {args.out / 'figures'}/")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.report", main))
