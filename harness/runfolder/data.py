"""Run folders read as plain data: no torch, no SB3, no re-validation against the current methods.

A run folder stays readable after the methods or the schema change: only the files'
own contents (config.yaml, test.json, episodes.csv) are read, columns by name.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from harness.core.errors import HarnessError
from harness.core.stats import SOLVED
from harness.core.tasks import PAPER_TASK, task
from harness.core.yamlio import read_mapping
from harness.runfolder.status import is_finished


@dataclass(frozen=True)
class RunData:
    """One finished, tested run: its config as written, its test result and its episodes."""

    run_dir: Path
    experiment: str
    seed: int
    config: dict[str, Any]
    test: dict[str, Any]
    episodes: pd.DataFrame
    epochs: pd.DataFrame | None = None  # on-policy updates (epochs.csv), if any
    evaluations: pd.DataFrame | None = None  # periodic greedy evaluations (evaluations.csv), if any

    @property
    def method(self) -> str:
        return str(self.config.get("method", "?"))

    @property
    def paper_score(self) -> float | None:
        return self.config.get("paper_score")

    @property
    def env_id(self) -> str:
        return task_of(self.config)

    @property
    def threshold(self) -> float | None:
        return threshold(self.test, self.env_id)


def task_of(config: dict[str, Any]) -> str:
    """The task a run config.yaml names (env.id; older run folders, which have none: CartPole-v1)."""
    return str((config.get("env") or {}).get("id", PAPER_TASK))


def threshold(test: dict[str, Any], env_id: str | None) -> float | None:
    """The reward threshold a test mean solves: test.json's ``threshold``; for a test.json written
    before it had one, CartPole's constant, else the registered spec's (gymnasium imported only then);
    None for a task without one or an id this gymnasium does not register."""
    if "threshold" in test:
        return test["threshold"]
    if env_id in (None, PAPER_TASK):
        return SOLVED if env_id else None
    try:
        return task(env_id).threshold
    except HarnessError:
        return None


class DamagedRun(Exception):
    """A finished run folder whose files cannot be read as a run's: the message says which and why."""


EPISODE_REQUIRED = ("episode", "timesteps", "score", "wall_s")


def _episodes(path: Path) -> pd.DataFrame:
    try:
        episodes = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as error:
        raise DamagedRun(f"episodes.csv unreadable: {str(error).splitlines()[0]}") from None
    missing = [c for c in EPISODE_REQUIRED if c not in episodes.columns]
    if missing:
        raise DamagedRun(f"episodes.csv lacks column {missing[0]}")
    if episodes.empty or episodes[list(EPISODE_REQUIRED)].isna().any().any():
        raise DamagedRun("episodes.csv is empty or has a cut or empty row")
    return episodes


def _optional_csv(path: Path) -> pd.DataFrame | None:
    """A CSV a run may have (epochs.csv, evaluations.csv); a damaged one is DamagedRun too."""
    if not path.is_file():
        return None
    try:
        return pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as error:
        raise DamagedRun(f"{path.name} unreadable: {str(error).splitlines()[0]}") from None


def read_test(path: Path) -> dict[str, Any]:
    """A run's test.json; :class:`DamagedRun` if it is unreadable or lacks its mean and scores."""
    try:
        test = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise DamagedRun(f"test.json unreadable: {error}") from None
    if not isinstance(test, dict) or not isinstance(test.get("mean"), (int, float)):
        raise DamagedRun("test.json has no test mean")
    if not isinstance(test.get("scores"), list) or not test["scores"]:
        raise DamagedRun("test.json has no test scores")
    return test


def read_run(run_dir: Path) -> RunData:
    """A finished run folder's files; :class:`DamagedRun` if one of them is cut, empty or malformed."""
    try:
        config = read_mapping(run_dir / "config.yaml")
    except HarnessError as error:
        raise DamagedRun(str(error)) from None
    return RunData(
        run_dir=run_dir,
        experiment=run_dir.parent.name,
        seed=int(run_dir.name.removeprefix("seed-")),
        config=config,
        test=read_test(run_dir / "test.json"),
        episodes=_episodes(run_dir / "episodes.csv"),
        epochs=_optional_csv(run_dir / "epochs.csv"),
        evaluations=_optional_csv(run_dir / "evaluations.csv"),
    )


def run_folders(runs_dir: Path) -> list[Path]:
    """Every ``runs_dir/EXPERIMENT/seed-N`` folder, sorted by experiment and folder name."""
    return sorted(
        (p for p in Path(runs_dir).glob("*/seed-*") if p.is_dir() and p.name.removeprefix("seed-").isdigit()),
        key=lambda p: (p.parent.name, p.name),
    )


def test_episodes_text(found: dict[str, list[RunData]]) -> str:
    """The test episodes per run, as the test.json files say (``100``, or ``10 or 100``)."""
    counts = {
        int(run.test.get("episodes", len(run.test["scores"]))) for runs in found.values() for run in runs
    }
    return " or ".join(str(n) for n in sorted(counts))


def finished_runs(runs_dir: Path) -> tuple[dict[str, list[RunData]], list[str]]:
    """Finished, tested runs under ``runs_dir/EXPERIMENT/seed-N``, by experiment, in seed order, and
    one line for each damaged run left out."""
    found: dict[str, list[RunData]] = {}
    damaged: list[str] = []
    for run_dir in run_folders(runs_dir):
        if not is_finished(run_dir):
            continue
        try:
            run = read_run(run_dir)
        except DamagedRun as error:
            damaged.append(f"{run_dir} is damaged ({error}); left out")
            continue
        found.setdefault(run_dir.parent.name, []).append(run)
    for runs in found.values():
        runs.sort(key=lambda run: run.seed)
    return found, damaged


def last_episode(run_dir: Path) -> dict[str, str] | None:
    """The last complete row of a run's episodes.csv (columns by name), or None.

    A row cut mid-write, or the header alone, gives None or the row before; ValueError if the file
    is not text.
    """
    path = Path(run_dir) / "episodes.csv"
    if not path.is_file():
        return None
    last = None
    with open(path, newline="") as handle:
        for row in csv.DictReader(handle):
            needed = (row.get("episode"), row.get("timesteps"), row.get("wall_s"))
            if None not in row.values() and "" not in needed:
                last = row
    return last


def training_seconds(run_dir: Path) -> float | None:
    """The training wall time of a run: ``wall_s`` of the last row of episodes.csv, if any."""
    last = last_episode(run_dir)
    return float(last["wall_s"]) if last else None
