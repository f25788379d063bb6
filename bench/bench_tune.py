"""Tuning throughput: trials/hour with --jobs 1 against --jobs 2, and trial cost with pruning against without.

Each measurement is a fresh study of bench/bench-study.yaml (ddqn's space on a 6,000-step budget)
run through ``python -m harness.tune`` in a temporary folder, all in this one run. Both sides train
the same trials: the study is created with the same random configurations enqueued (Optuna's
``enqueue_trial``, drawn once from the space), so the ratio measures the workers, not which
configurations each side's sampler happened to draw (TPE draws differ between one worker and two,
and trial cost varies with the network). The sides alternate over ``--rounds`` (jobs 1 first in even
rounds, jobs 2 first and the studies in reverse order in odd ones), and each side's walls and trials
are summed over the rounds. Each study's line also gives the trials' summed time and how busy its
workers were: with pruning, two workers judge a trial against fewer finished trials than one worker
would (the median rule waits for its start-up trials, and a trial's peers may still be running), so
they can do more work for the same count of finished trials; the default pruner counts running
trials that reached the step as peers (harness.tuning.pruning), and ``pruned-completed`` runs
Optuna's MedianPruner for comparison. Goals: jobs-2 / jobs-1 trials per hour >= 1.7; unpruned /
pruned mean trial cost >= 2. Each study process pays its start-up (imports, storage) once, so short
pruned trials dilute the jobs-2 gain. The machine's own ceiling comes first: the same short training
run alone, then two copies at once (separate processes, one torch thread each, alternating over
rounds); 2 x alone / pair is the most any two workers can gain here, whatever the harness does.
``--jobs 1`` gives its one worker both cores' torch threads, so its run alone with two threads is
measured too: two workers can gain at most 2 x (one thread alone) / pair over it, divided by what
the second thread buys.
Run: .venv/bin/python -m bench.bench_tune --trials 12 --rounds 2
"""

from __future__ import annotations

import argparse
import functools
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

from bench.common import ROOT, alternate, medians

STUDY = Path(__file__).with_name("bench-study.yaml")
# The studies each round runs, by --pruner: the default median rule (running peers counted,
# harness.tuning.pruning), Optuna's own MedianPruner (completed trials only), and none.
PRUNERS = {"unpruned": "none", "pruned": "median", "pruned-completed": "completed-median"}


def _env() -> dict[str, str]:
    return {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONPATH": str(ROOT)}


def bench_params(count: int) -> list[dict[str, object]]:
    """``count`` configurations of the bench study's space, drawn at random once (seed 0)."""
    from harness.tuning.study import load_study, suggest

    space = load_study(str(STUDY)).space
    drawer = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    return [suggest(drawer.ask(), space) for _ in range(count)]


def run_study(
    trials: int, jobs: int, pruner: str, params: list[dict[str, object]]
) -> tuple[float, int, int, float]:
    """Wall seconds, finished trials, pruned trials and the trials' summed seconds (the work done) of
    one fresh study that starts from ``params``."""
    with tempfile.TemporaryDirectory() as tmp:
        journal = Path(tmp) / "runs" / "studies" / STUDY.stem / "journal.log"
        journal.parent.mkdir(parents=True)
        storage = JournalStorage(JournalFileBackend(str(journal)))
        queued = optuna.create_study(study_name=STUDY.stem, storage=storage, direction="maximize")
        for values in params:
            queued.enqueue_trial(values)
        start = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "harness.tune",
                str(STUDY),
                "--trials",
                str(trials),
                "--jobs",
                str(jobs),
                "--pruner",
                pruner,
                "--no-progress",
                "--no-validate",  # trials only: the validation stage is timed by no side
            ],
            cwd=tmp,
            env=_env(),
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - start
        study = optuna.load_study(
            study_name=STUDY.stem, storage=JournalStorage(JournalFileBackend(str(journal)))
        )
        finished = study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))
        pruned = [t for t in finished if t.state == TrialState.PRUNED]
        work = sum(
            (t.datetime_complete - t.datetime_start).total_seconds()
            for t in finished
            if t.datetime_complete and t.datetime_start
        )
    return wall, len(finished), len(pruned), work


SCALING_RUN = ["ddqn-initial", "--set", "budget.episodes=null", "--set", "budget.timesteps=4000"]


def _training_process(run_dir: Path, threads: int = 1) -> subprocess.Popen[bytes]:
    command = [sys.executable, "-m", "harness.train", *SCALING_RUN, "--no-test", "--no-progress"]
    command += ["--threads", str(threads), "--run-dir", str(run_dir)]
    return subprocess.Popen(command, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _timed(processes: list[subprocess.Popen[bytes]]) -> float:
    start = time.perf_counter()
    if any(process.wait() != 0 for process in processes):
        raise RuntimeError("the scaling run failed")
    return time.perf_counter() - start


def machine_scaling(rounds: int = 2) -> tuple[float, float]:
    """(2 x one-thread alone / pair, one-thread alone / two-thread alone), medians over rounds."""
    ratios, threads = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for index in range(rounds):
            alone = _timed([_training_process(Path(tmp) / f"alone-{index}")])
            both = _timed([_training_process(Path(tmp) / f"two-threads-{index}", threads=2)])
            pair = _timed([_training_process(Path(tmp) / f"pair-{index}-{k}") for k in range(2)])
            ratios.append(2 * alone / pair)
            threads.append(alone / both)
            print(
                f"scaling round {index}: one thread alone {alone:.1f} s, two threads alone {both:.1f} s, "
                f"two one-thread runs at once {pair:.1f} s",
                flush=True,
            )
    middle = medians({"pair": ratios, "threads": threads})
    return middle["pair"], middle["threads"]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--trials", type=int, default=12, help="trials per study (default 12)")
    parser.add_argument("--rounds", type=int, default=2, help="rounds of the studies, sides alternating")
    parser.add_argument("--no-scaling", action="store_true", help="skip the machine's two-process ceiling")
    parser.add_argument(
        "--kinds",
        nargs="+",
        choices=tuple(PRUNERS),
        default=list(PRUNERS),
        help="which studies",
    )
    args = parser.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if not args.no_scaling:
        pair, threads = machine_scaling()
        print(f"machine ceiling, two processes / one: {pair:.2f}x", flush=True)
        print(
            f"a second torch thread for one run: {threads:.2f}x; ceiling over --jobs 1: {pair / threads:.2f}x"
        )
    params = bench_params(args.trials + 4)  # jobs 2 may start a trial or two past --trials
    jobs_of = {f"jobs {jobs}, {kind}": (jobs, kind) for kind in args.kinds for jobs in (1, 2)}

    def show(round_index: int, label: str, study: tuple[float, int, int, float]) -> None:
        wall, finished, pruned, work = study
        jobs = jobs_of[label][0]
        print(
            f"round {round_index} {label:<26} {finished} trials ({pruned} pruned) in {wall:6.1f} s: "
            f"{3600 * finished / wall:6.1f} trials/hour, {wall / finished:5.1f} s/trial; "
            f"trials' summed time {work:6.1f} s, busy {work / (jobs * wall):.0%} of {jobs} worker(s)",
            flush=True,
        )

    sides = {
        label: functools.partial(run_study, args.trials, jobs, PRUNERS[kind], params)
        for label, (jobs, kind) in jobs_of.items()
    }
    studies = alternate(sides, args.rounds, each=show)
    totals = {  # each side's summed walls and finished trials
        label: (sum(study[0] for study in runs), sum(study[1] for study in runs))
        for label, runs in studies.items()
    }
    rate = {k: v[1] / v[0] for k, v in totals.items()}
    cost = {k: v[0] / v[1] for k, v in totals.items()}
    for kind in args.kinds:
        print(
            f"trials/hour jobs 2 / jobs 1 ({kind}, {args.rounds} rounds): "
            f"{rate[f'jobs 2, {kind}'] / rate[f'jobs 1, {kind}']:.2f} (goal >= 1.7)"
        )
    if {"unpruned", "pruned"} <= set(args.kinds):
        saving = cost["jobs 1, unpruned"] / cost["jobs 1, pruned"]
        print(f"mean trial cost unpruned / pruned (jobs 1): {saving:.2f} (goal >= 2)")


if __name__ == "__main__":
    main()
