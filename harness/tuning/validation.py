"""The validation stage of a study (``harness.tune METHOD --validate N``): the top trials on fresh seeds.

A trial's value comes from a few training seeds and short evaluations, so the best value is partly
luck. Here the N best complete trials are each retrained on ``VALIDATION_SEEDS`` (disjoint from the
trial seeds and from the seeds ``make reproduce`` trains) with the trial's budget, and tested on the
100 held-out test episodes, as a reproduce run is. The configuration kept is the one whose worst
validation seed is best (ties: the higher mean, then the shorter median training wall time): the bar a
tuned row must pass is every seed solving CartPole, and then its wall time against the zoo row's. Run
folders go to runs/studies/NAME/validation/trial-K/seed-S and are resumed like ``make reproduce``'s
(a finished run is kept, a killed one restarted). Outputs beside the study's: validation.csv,
validation.md and best.yaml, whose provenance carries the per-seed test means and the median wall.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from pathlib import Path

import optuna
from optuna.trial import FrozenTrial, TrialState

from harness.core.stats import SOLVED
from harness.core.tasks import PAPER_TASK
from harness.core.yamlio import dump_yaml
from harness.envs.episodes import VALIDATION_SEED_BASE
from harness.execution.progress import Workload
from harness.execution.reproduce import Job, run_jobs
from harness.runfolder.data import read_test, threshold, training_seconds
from harness.runfolder.status import is_finished, write_atomic
from harness.tuning.outputs import tuned_experiment
from harness.tuning.study import StudyDef, trial_raw

VALIDATION_SEEDS = tuple(VALIDATION_SEED_BASE + index for index in range(5))


@dataclass(frozen=True)
class Candidate:
    """One validated trial: its study value, its test mean and training wall seconds on each validation
    seed (evaluations during training included, as the reproduce report counts them)."""

    trial: int
    value: float
    scores: tuple[float, ...]
    walls: tuple[float, ...] = ()
    threshold: float = SOLVED  # the task's: a test mean at least this solves it (test.json's)

    @property
    def wall(self) -> float:
        """Median training wall seconds over the validation seeds (inf when unknown)."""
        return statistics.median(self.walls) if self.walls else float("inf")

    @property
    def worst(self) -> float:
        return min(self.scores)

    @property
    def mean(self) -> float:
        return statistics.fmean(self.scores)

    @property
    def solved(self) -> int:
        return sum(score >= self.threshold for score in self.scores)


def run_folder(folder: Path, trial: int, seed: int) -> Path:
    """The run folder of ``trial`` on validation ``seed``."""
    return folder / f"trial-{trial}" / f"seed-{seed}"


def feasible(trial: FrozenTrial) -> bool:
    """Whether every constraint of ``trial`` (``trial.wall_limit``'s, harness.tuning.study) is met."""
    return all(value <= 0 for value in trial.constraints.values())


def top_trials(study: optuna.Study, count: int) -> list[FrozenTrial]:
    """The ``count`` complete trials with the highest values, feasible ones first (ties: the earlier
    trial), then every other complete trial that was enqueued (``--enqueue``: an earlier study's
    pick, whatever this study's value says of it: the validation, not the trial value, judges a
    configuration)."""
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    top = sorted(complete, key=lambda t: (not feasible(t), -(t.value or 0.0), t.number))[:count]
    chosen = {t.number for t in top}
    enqueued = [t for t in complete if "fixed_params" in t.system_attrs and t.number not in chosen]
    return top + sorted(enqueued, key=lambda t: t.number)


def choose(candidates: list[Candidate], wall_limit: float | None = None) -> Candidate:
    """The robust choice: the best worst seed, then the best mean, then the shortest median wall time
    (many configurations tie at 500 on every seed; the faster one is the better tuned row), then the
    best study value; with ``wall_limit``, among the candidates that pass the bar (every seed solved
    and the median wall within the limit) when any does, since the bar asks for both."""
    if wall_limit is not None:
        passing = [c for c in candidates if c.solved == len(c.scores) and c.wall <= wall_limit]
        candidates = passing or candidates
    return max(candidates, key=lambda c: (c.worst, c.mean, -c.wall, c.value))


def validate_top_trials(
    study: optuna.Study, study_def: StudyDef, study_dir: Path, count: int, jobs: int, progress: bool = True
) -> Candidate:
    """Train and test the top ``count`` trials on every validation seed (resumable); write the outputs
    and return the chosen candidate."""

    folder = study_dir / "validation"
    trials = top_trials(study, count)
    counted = Workload("timesteps", int(study_def.budget["timesteps"]))  # the progress bar's unit of work
    jobs_todo: list[Job] = []
    for trial in trials:
        experiment = folder / f"trial-{trial.number}.yaml"
        text = dump_yaml(trial_raw(study_def, trial.params))
        if not experiment.is_file() or experiment.read_text() != text:
            folder.mkdir(parents=True, exist_ok=True)
            write_atomic(experiment, text)
        for seed in VALIDATION_SEEDS:
            run_dir = run_folder(folder, trial.number, seed)
            if not is_finished(run_dir):
                jobs_todo.append(Job(str(experiment), seed, run_dir, estimate_s=60.0, budget=counted))
    if jobs_todo:
        print(f"validation: {len(jobs_todo)} runs ({len(trials)} trials x {len(VALIDATION_SEEDS)} seeds)")
        failures = run_jobs(
            jobs_todo, min(jobs, len(jobs_todo)), {j.key: j.estimate_s for j in jobs_todo}, progress
        )
        if failures:
            raise RuntimeError(f"validation runs failed: {'; '.join(failures[:3])}")
    candidates = []
    for trial in trials:
        runs = [run_folder(folder, trial.number, seed) for seed in VALIDATION_SEEDS]
        tests = [read_test(run_dir / "test.json") for run_dir in runs]
        # a test.json without its threshold predates the other tasks: CartPole's
        solved_at = threshold(tests[0], PAPER_TASK)
        candidates.append(
            Candidate(
                trial.number,
                float(trial.value or 0.0),
                tuple(float(test["mean"]) for test in tests),
                tuple(training_seconds(run_dir) or float("inf") for run_dir in runs),
                SOLVED if solved_at is None else float(solved_at),
            )
        )
    return write_validation(study, study_def, study_dir, candidates)


def write_validation(
    study: optuna.Study, study_def: StudyDef, study_dir: Path, candidates: list[Candidate]
) -> Candidate:
    """validation.csv, validation.md and best.yaml (the chosen trial, its validation scores kept);
    the chosen candidate (:func:`choose`, with the study's wall limit)."""
    seeds = [f"seed_{seed}" for seed in VALIDATION_SEEDS]
    lines = [",".join(["trial", "value", *seeds, "mean", "worst", "solved", "median_wall_s"])]
    table = [
        f"| trial | study value | test mean per validation seed ({', '.join(map(str, VALIDATION_SEEDS))}) "
        f"| mean | worst | seeds >= {candidates[0].threshold:g} | median training s |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    best = choose(candidates, study_def.wall_limit)
    for c in candidates:
        lines.append(
            ",".join(map(str, [c.trial, round(c.value, 3), *c.scores, round(c.mean, 3), c.worst, c.solved]))
            + f",{c.wall:.2f}"
        )
        mark = " (chosen)" if c is best else ""
        table.append(
            f"| {c.trial}{mark} | {c.value:.1f} | {' '.join(f'{s:.1f}' for s in c.scores)} | {c.mean:.1f} "
            f"| {c.worst:.1f} | {c.solved}/{len(c.scores)} | {c.wall:.1f} |"
        )
    write_atomic(study_dir / "validation.csv", "\n".join(lines) + "\n")
    header = (
        f"# Validation of study {study.study_name}\n\nThe top complete trials (and any enqueued one), "
        f"{len(candidates)} in all, each retrained on {len(VALIDATION_SEEDS)} fresh seeds with the trial "
        "budget and tested on 100 held-out episodes; chosen by the worst seed, then the mean, then the "
        "median training wall time (evaluations during training included).\n\n"
    )
    write_atomic(study_dir / "validation.md", header + "\n".join(table) + "\n")
    trial = study.trials[best.trial]
    validation = {
        "seeds": list(VALIDATION_SEEDS),
        "test_means": list(best.scores),
        "worst": best.worst,
        "mean": round(best.mean, 3),
        "candidates": len(candidates),
        "median_training_s": round(best.wall, 2),
    }
    write_atomic(study_dir / "best.yaml", dump_yaml(tuned_experiment(study, study_def, trial, validation)))
    return best
