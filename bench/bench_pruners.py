"""The study pruners on one study budget: ``--pruner median`` (the default) against ``--pruner wilcoxon``.

Each side is ``python -m harness.tune STUDY --jobs J --trials N --sampler-seed S --pruner P`` as a user
types it, in a fresh temporary folder (no journal), validation on (its default 5 trials). Both sides
start from the same enqueued configurations and the same TPE seed, so they differ only in their
pruner and in what TPE draws once the pruner's decisions differ. Per side, from its journal and its
validation.csv:

- trials per hour: finished trials (complete and pruned) over the span from the first trial's start
  to the last one's end (the validation's runs are not trials);
- env steps of training per trial, from the trials' run folders: what a pruned trial saves;
- the validated pick: its trial, its seeds solved out of 5 and its worst test mean;
- the command's whole wall, validation included.

The sides run one after the other (never at once), median first unless ``--wilcoxon-first``. The
ratio wilcoxon / median of trials per hour is measured in this one run.
Run: .venv/bin/python -m bench.bench_pruners --study ddqn --trials 20 --jobs 2
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

from harness.runfolder.data import last_episode

FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)


def run_side(study: str, pruner: str, trials: int, jobs: int, seed: int, folder: Path) -> dict[str, float]:
    name = f"{Path(study).stem}-{pruner}"
    command = [
        sys.executable, "-m", "harness.tune", study, "--jobs", str(jobs), "--trials", str(trials),
        "--sampler-seed", str(seed), "--pruner", pruner, "--study-name", name, "--no-progress",
    ]  # fmt: skip
    start = time.perf_counter()
    result = subprocess.run(command, cwd=folder, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if result.returncode != 0:
        raise SystemExit(f"{pruner}: harness.tune failed:\n{result.stderr[-2000:]}")
    study_dir = folder / "runs" / "studies" / name
    storage = JournalStorage(JournalFileBackend(str(study_dir / "journal.log")))
    finished = optuna.load_study(study_name=name, storage=storage).get_trials(states=FINISHED)
    span = max(t.datetime_complete for t in finished) - min(t.datetime_start for t in finished)
    with (study_dir / "validation.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    chosen = max(rows, key=lambda row: (int(row["solved"]), float(row["worst"])))
    lasts = [last_episode(run_dir) for run_dir in (study_dir / "trials").glob("trial-*/seed-*")]
    steps = [int(last["timesteps"]) for last in lasts if last]
    return {
        "finished": len(finished),
        "pruned": sum(t.state == TrialState.PRUNED for t in finished),
        "trials_per_hour": len(finished) / (span.total_seconds() / 3600),
        "steps_per_trial": sum(steps) / len(finished),
        "chosen": int(chosen["trial"]),
        "solved": int(chosen["solved"]),
        "worst": float(chosen["worst"]),
        "wall_s": wall,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.bench_pruners", description=__doc__)
    parser.add_argument(
        "--study", default="ddqn", help="a study in studies/ (or a study file's path) with objective: final"
    )
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0, help="the TPE seed of both sides")
    parser.add_argument("--wilcoxon-first", action="store_true")
    args = parser.parse_args(argv)
    order = ["wilcoxon", "median"] if args.wilcoxon_first else ["median", "wilcoxon"]
    results = {}
    with tempfile.TemporaryDirectory(prefix="bench-pruners-") as tmp:
        for pruner in order:
            folder = Path(tmp) / pruner
            folder.mkdir()
            results[pruner] = run_side(args.study, pruner, args.trials, args.jobs, args.seed, folder)
            print(pruner, {k: round(v, 2) for k, v in results[pruner].items()}, flush=True)
    ratio = results["wilcoxon"]["trials_per_hour"] / results["median"]["trials_per_hour"]
    print(f"trials per hour, wilcoxon / median: {ratio:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
