"""Tuning throughput: trials/hour with --jobs 1 against --jobs 2, and trial cost with pruning against without.

Each measurement is a fresh study of bench/bench-study.yaml (ddqn's space on a 6,000-step budget)
run through ``python -m harness.tune`` in a temporary folder, all in this one run, same sampler seed.
Goals: jobs-2 / jobs-1 trials per hour >= 1.7; unpruned / pruned mean trial cost >= 2. Each study
process pays its start-up (imports, storage) once, so short pruned trials dilute the jobs-2 gain.
The machine's own ceiling comes first: the same short training run alone, then two copies at once
(separate processes, one torch thread each, alternating over rounds); 2 x alone / pair is the most
any two workers can gain here, whatever the harness does.
Run: .venv/bin/python bench/bench_tune.py --trials 12
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

STUDY = Path(__file__).with_name("bench-study.yaml")


def _env() -> dict[str, str]:
    return {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONPATH": str(Path(__file__).parent.parent)}


def run_study(trials: int, jobs: int, pruner: str) -> tuple[float, int, int]:
    """Wall seconds, finished trials and pruned trials of one fresh study."""
    with tempfile.TemporaryDirectory() as tmp:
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
            ],
            cwd=tmp,
            env=_env(),
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - start
        journal = Path(tmp) / "runs" / "studies" / STUDY.stem / "journal.log"
        study = optuna.load_study(
            study_name=STUDY.stem, storage=JournalStorage(JournalFileBackend(str(journal)))
        )
        finished = study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))
        pruned = [t for t in finished if t.state == TrialState.PRUNED]
    return wall, len(finished), len(pruned)


SCALING_RUN = ["ddqn-initial", "--set", "budget.episodes=null", "--set", "budget.timesteps=4000"]


def _training_process(run_dir: Path) -> subprocess.Popen[bytes]:
    command = [sys.executable, "-m", "harness.train", *SCALING_RUN, "--no-test", "--no-progress"]
    command += ["--threads", "1", "--run-dir", str(run_dir)]
    return subprocess.Popen(command, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def machine_scaling(rounds: int = 2) -> float:
    """2 x (wall of one run alone) / (wall of two identical runs at once), median over rounds."""
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        for index in range(rounds):
            start = time.perf_counter()
            if _training_process(Path(tmp) / f"alone-{index}").wait() != 0:
                raise RuntimeError("the scaling run failed")
            alone = time.perf_counter() - start
            start = time.perf_counter()
            pair = [_training_process(Path(tmp) / f"pair-{index}-{k}") for k in range(2)]
            if any(process.wait() != 0 for process in pair):
                raise RuntimeError("the scaling run failed")
            together = time.perf_counter() - start
            ratios.append(2 * alone / together)
            print(f"scaling round {index}: alone {alone:.1f} s, two at once {together:.1f} s", flush=True)
    return statistics.median(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--trials", type=int, default=12, help="trials per study (default 12)")
    parser.add_argument("--no-scaling", action="store_true", help="skip the machine's two-process ceiling")
    args = parser.parse_args()
    if not args.no_scaling:
        print(f"machine ceiling, two processes / one: {machine_scaling():.2f}x", flush=True)
    results = {}
    for label, jobs, pruner in (
        ("jobs 1, unpruned", 1, "none"),
        ("jobs 2, unpruned", 2, "none"),
        ("jobs 1, pruned", 1, "median"),
        ("jobs 2, pruned", 2, "median"),
    ):
        wall, finished, pruned = run_study(args.trials, jobs, pruner)
        results[label] = (wall, finished, pruned)
        print(
            f"{label:<17} {finished} trials ({pruned} pruned) in {wall:6.1f} s: "
            f"{3600 * finished / wall:6.1f} trials/hour, {wall / finished:5.1f} s/trial",
            flush=True,
        )
    rate = {k: v[1] / v[0] for k, v in results.items()}
    cost = {k: v[0] / v[1] for k, v in results.items()}
    for kind in ("unpruned", "pruned"):
        print(
            f"trials/hour jobs 2 / jobs 1 ({kind}): {rate[f'jobs 2, {kind}'] / rate[f'jobs 1, {kind}']:.2f} "
            "(goal >= 1.7)"
        )
    saving = cost["jobs 1, unpruned"] / cost["jobs 1, pruned"]
    print(f"mean trial cost unpruned / pruned (jobs 1): {saving:.2f} (goal >= 2)")


if __name__ == "__main__":
    main()
