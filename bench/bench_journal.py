"""What a journal-file study costs a trial in storage alone: one worker against two.

Each trial of a fresh study on a JournalFileBackend (the storage ``harness.tune`` uses without
``--storage``) does the storage work of a short pruned harness trial and no training: a parameter,
five user attributes, and eight ``report`` + ``should_prune`` (the median pruner) calls. The
trials' mean duration is then the storage's own cost per trial, with one worker process and with
two forked ones writing the same file (alternating over ``--rounds``). It bounds how much of
bench_tune's pruned jobs-2 / jobs-1 gap the journal can explain: bench_tune's pruned trials last
about 2 s.
Run: .venv/bin/python -m bench.bench_journal --trials 60 --rounds 2
"""

from __future__ import annotations

import argparse
import functools
import multiprocessing
import tempfile
import time
from pathlib import Path

import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend

from bench.common import alternate

REPORTS, ATTRS = 8, 5


def objective(trial: optuna.Trial) -> float:
    x = trial.suggest_float("x", 0.0, 1.0)
    for k in range(ATTRS):
        trial.set_user_attr(f"attr{k}", k)
    for step in range(REPORTS):
        trial.report(x * step, step)
        if trial.should_prune():
            raise optuna.TrialPruned()
    return x


def work(path: str, trials: int, seed: int) -> None:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.load_study(
        study_name="bench",
        storage=JournalStorage(JournalFileBackend(path)),
        sampler=optuna.samplers.TPESampler(seed=seed),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=2),
    )
    study.optimize(objective, n_trials=trials)


def measure(folder: Path, jobs: int, trials: int) -> tuple[float, float]:
    """(wall seconds, mean trial duration in seconds) of one fresh study with ``jobs`` workers."""
    path = str(folder / f"jobs{jobs}-{time.time_ns()}.log")
    optuna.create_study(
        study_name="bench", storage=JournalStorage(JournalFileBackend(path)), direction="maximize"
    )
    start = time.perf_counter()
    context = multiprocessing.get_context("fork")
    workers = [context.Process(target=work, args=(path, trials // jobs, index)) for index in range(jobs)]
    for process in workers:
        process.start()
    for process in workers:
        process.join()
    wall = time.perf_counter() - start
    study = optuna.load_study(study_name="bench", storage=JournalStorage(JournalFileBackend(path)))
    durations = [
        (t.datetime_complete - t.datetime_start).total_seconds() for t in study.trials if t.datetime_complete
    ]
    return wall, sum(durations) / len(durations)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--trials", type=int, default=60, help="trials a study (default 60)")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds (default 2)")
    args = parser.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    def show(round_: int, side: str, result: tuple[float, float]) -> None:
        wall, mean = result
        print(
            f"round {round_} {side}: {args.trials} trials in {wall:.2f} s, "
            f"storage {1000 * mean:.1f} ms a trial",
            flush=True,
        )

    with tempfile.TemporaryDirectory() as folder:
        sides = {
            f"jobs {jobs}": functools.partial(measure, Path(folder), jobs, args.trials) for jobs in (1, 2)
        }
        alternate(sides, args.rounds, each=show)


if __name__ == "__main__":
    main()
