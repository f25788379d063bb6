"""The runs table: one row per run folder (status, progress, test mean, wall), and two experiments
compared on their shared seeds. The command is ``python -m harness.runs``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.core.errors import HarnessError
from harness.core.stats import mean_ci
from harness.core.yamlio import read_mapping
from harness.runfolder.data import DamagedRun, last_episode, read_test, run_folders, task_of
from harness.runfolder.data import threshold as data_threshold
from harness.runfolder.status import read_status, running_elsewhere

COLUMNS = (
    "experiment",
    "seed",
    "task",
    "status",
    "episodes",
    "timesteps",
    "test_mean",
    "solved",
    "wall_s",
    "run_dir",
)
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
    task: str | None = None  # the env id its config.yaml names
    solved: bool | None = None  # test mean >= the task's reward_threshold (None: untested, or none)


def run_row(run_dir: Path) -> RunRow:
    """One run folder as a row; a file that cannot be read makes the status ``damaged``."""
    experiment, seed = run_dir.parent.name, int(run_dir.name.removeprefix("seed-"))
    state = read_status(run_dir) or "damaged"
    detail, task = "", _task(run_dir)
    threshold = None
    try:
        last = last_episode(run_dir)
        test_path = run_dir / "test.json"
        test = read_test(test_path) if test_path.is_file() else None
        test_mean = None if test is None else float(test["mean"])
        threshold = None if test is None else data_threshold(test, task)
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
    solved = None if test_mean is None or threshold is None else test_mean >= threshold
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
        task,
        solved,
    )


def _task(run_dir: Path) -> str | None:
    """The env id of a run folder's config.yaml (older ones: CartPole-v1); None if it is unreadable."""
    try:
        return task_of(read_mapping(run_dir / "config.yaml"))
    except (HarnessError, OSError):
        return None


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
