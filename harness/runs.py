"""``python -m harness.runs [RUNS_DIR]``: every run folder in one table, from its files alone.

Columns: experiment, seed, status (done, trained (not yet tested), running, killed (status still
running, its process gone), failed, damaged), training episodes and env steps so far, test mean,
training wall seconds and the folder. ``--compare A B`` prints two experiments' per-seed test means
side by side, with the mean difference (B - A) over the seeds both have and its 95% bootstrap CI.
No torch import: it reads files only.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.core.cli import ArgumentParser, run_cli
from harness.core.errors import HarnessError
from harness.core.stats import mean_ci
from harness.runfolder.data import DamagedRun, last_episode, read_test, run_folders
from harness.runfolder.status import RUNS_DIR, read_status, running_elsewhere

COLUMNS = ("experiment", "seed", "status", "episodes", "timesteps", "test_mean", "wall_s", "run_dir")
STATUSES = ("done", "trained", "running", "killed", "failed", "damaged")


@dataclass(frozen=True)
class RunRow:
    experiment: str
    seed: int
    status: str
    episodes: int | None
    timesteps: int | None
    test_mean: float | None
    wall_s: float | None
    run_dir: Path
    detail: str = ""


def run_row(run_dir: Path) -> RunRow:
    """One run folder as a row; a file that cannot be read makes the status ``damaged``."""
    experiment, seed = run_dir.parent.name, int(run_dir.name.removeprefix("seed-"))
    state = read_status(run_dir) or "damaged"
    detail = ""
    try:
        last = last_episode(run_dir)
        test_path = run_dir / "test.json"
        test_mean = float(read_test(test_path)["mean"]) if test_path.is_file() else None
    except DamagedRun as error:  # the report's rule for a damaged test.json
        last, test_mean, state, detail = None, None, "damaged", str(error)
    except (ValueError, UnicodeDecodeError) as error:  # episodes.csv that is not text
        last, test_mean, state, detail = None, None, "damaged", f"{type(error).__name__}: {error}"
    if state == "done" and test_mean is None:
        state = "trained"
    elif state == "running" and not running_elsewhere(run_dir):
        state = "killed"
    elif state == "failed":
        detail = (run_dir / "status").read_text().strip().removeprefix("failed:").strip()
    return RunRow(
        experiment,
        seed,
        state,
        int(last["episode"]) if last else None,
        int(last["timesteps"]) if last else None,
        test_mean,
        float(last["wall_s"]) if last else None,
        run_dir,
        detail,
    )


def table(runs_dir: Path, experiment: str | None = None, status: str | None = None) -> pd.DataFrame:
    """Every ``runs_dir/EXPERIMENT/seed-N`` folder as a row, filtered by experiment and status."""
    if not Path(runs_dir).is_dir():
        raise HarnessError(f"{runs_dir} does not exist; train something first (make reproduce)")
    rows = [run_row(run_dir) for run_dir in run_folders(runs_dir)]
    rows = [r for r in rows if experiment in (None, r.experiment) and status in (None, r.status)]
    frame = pd.DataFrame([{c: getattr(r, c) for c in COLUMNS} for r in rows], columns=list(COLUMNS))
    return frame.sort_values(["experiment", "seed"]).reset_index(drop=True)


def compare(runs_dir: Path, first: str, second: str) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Per-seed test means of two experiments, and the difference over the seeds both have."""
    tested = table(runs_dir, status="done")
    means = {
        name: tested[tested["experiment"] == name].set_index("seed")["test_mean"] for name in (first, second)
    }
    for name, series in means.items():
        if series.empty:
            raise HarnessError(f"--compare: {name} has no tested runs in {runs_dir}")
    side = pd.concat(means, axis=1).sort_index()
    paired = side.dropna()
    differences = (paired[second] - paired[first]).to_numpy(float)
    low, high = mean_ci(differences) if len(differences) else (float("nan"), float("nan"))
    summary = {
        "seeds": len(differences),
        "difference": float(np.mean(differences)) if len(differences) else float("nan"),
        "ci_low": low,
        "ci_high": high,
    }
    return side, summary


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
