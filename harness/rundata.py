"""Run folders read as plain data: no torch, no SB3, no re-validation against today's methods.

A run folder written today stays readable after the methods or the schema change: only the files'
own contents (config.yaml, test.json, episodes.csv) are read, columns by name.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from harness.rundir import is_finished
from harness.yamlio import read_mapping


@dataclass(frozen=True)
class RunData:
    """One finished, tested run: its config as written, its test result and its episodes."""

    run_dir: Path
    experiment: str
    seed: int
    config: dict[str, Any]
    test: dict[str, Any]
    episodes: pd.DataFrame

    @property
    def method(self) -> str:
        return str(self.config.get("method", "?"))

    @property
    def paper_score(self) -> float | None:
        return self.config.get("paper_score")


def read_run(run_dir: Path) -> RunData:
    """A finished run folder's files (the caller checks :func:`is_finished` first)."""
    return RunData(
        run_dir=run_dir,
        experiment=run_dir.parent.name,
        seed=int(run_dir.name.removeprefix("seed-")),
        config=read_mapping(run_dir / "config.yaml"),
        test=json.loads((run_dir / "test.json").read_text()),
        episodes=pd.read_csv(run_dir / "episodes.csv"),
    )


def finished_runs(runs_dir: Path) -> dict[str, list[RunData]]:
    """Finished, tested runs under ``runs_dir/EXPERIMENT/seed-N``, by experiment, in seed order."""
    found: dict[str, list[RunData]] = {}
    for run_dir in sorted(Path(runs_dir).glob("*/seed-*")):
        if is_finished(run_dir):
            found.setdefault(run_dir.parent.name, []).append(read_run(run_dir))
    for runs in found.values():
        runs.sort(key=lambda run: run.seed)
    return found


def training_seconds(run_dir: Path) -> float | None:
    """The training wall time of a run: ``wall_s`` of the last row of episodes.csv, if any."""
    path = Path(run_dir) / "episodes.csv"
    if not path.is_file():
        return None
    last = None
    with open(path, newline="") as handle:
        for last in csv.DictReader(handle):  # noqa: B007 - the last row is the one wanted
            pass
    return float(last["wall_s"]) if last and last.get("wall_s") else None
