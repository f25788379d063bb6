"""An Optuna study as a library: settings, workers on a shared storage, the run and its outcome.

The command is ``python -m harness.tune``."""

from __future__ import annotations

import logging
import os
import socket
import statistics
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from harness.config.experiment import load_raw, resolve
from harness.core.cli import HeldStops
from harness.core.errors import HarnessError
from harness.execution.cluster import NODE_ENV, check_cluster_storage, tune_on_ray
from harness.execution.pool import Event, Task, can_fork, run_tasks, threads_per_worker
from harness.runfolder.status import RUNS_DIR
from harness.tuning.objective import run_trial, trial_seeds
from harness.tuning.outputs import FINISHED, preload, write_outputs
from harness.tuning.progress import StudyProgress
from harness.tuning.pruning import PeerMedianPruner
from harness.tuning.storage import is_journal, open_storage, redact, settle_running
from harness.tuning.study import StudyDef, load_study, space_params

CAUGHT = (ValueError, RuntimeError, FloatingPointError)  # e.g. NaN logits in a distribution


@dataclass(frozen=True)
class TuneSettings:
    """What ``harness.tune`` runs: the CLI's options, typed."""

    method: str
    trials: int = 20
    timeout: float | None = None
    jobs: int = 1
    storage: str | None = None
    study_name: str | None = None
    seeds_per_trial: int | None = None  # None: the study file's trial.seeds
    validate: int = 5  # then retrain the top N trials on the validation seeds (0: none; tuning.validation)
    sampler_seed: int | None = None  # None: drawn from the study name (:attr:`seed`)
    heartbeat: int = 10
    grace: int = 30
    pruner: str = "median"
    progress: bool = True
    ray: str | None = None  # a Ray cluster address: the --jobs workers run as tasks there
    enqueue: tuple[str, ...] = ()  # experiments whose (provenance) params are tried first
    task: str = "cartpole"  # whose study files: studies/ (CartPole) or studies/TASK/

    def __post_init__(self) -> None:
        if (
            self.trials < 1
            or self.jobs < 1
            or (self.seeds_per_trial is not None and self.seeds_per_trial < 1)
        ):
            raise HarnessError("--trials, --jobs and --seeds-per-trial must be at least 1")
        if self.validate < 0:
            raise HarnessError(f"--validate must be 0 (none) or more trials, got {self.validate}")

    @property
    def name(self) -> str:
        """The study name: ``--study-name``, else the study file's stem (with ``-TASK`` off CartPole)."""
        stem = Path(self.method).stem
        return self.study_name or (stem if self.task == "cartpole" else f"{stem}-{self.task}")

    @property
    def seed(self) -> int:
        """The TPE seed (worker i samples with seed + i): ``sampler_seed``, or one drawn from the study
        name, so that two studies do not draw the same start-up trials."""
        return self.sampler_seed if self.sampler_seed is not None else zlib.crc32(self.name.encode()) % 2**31

    @property
    def study_dir(self) -> Path:
        return RUNS_DIR / "studies" / self.name

    def storage_handle(self) -> optuna.storages.BaseStorage:
        return open_storage(self.storage, self.study_dir, self.heartbeat, self.grace)


@dataclass
class StudyOutcome:
    finished: int
    counts: dict[str, int]
    wall_s: float
    best: dict[str, Any] | None
    failures: list[str]
    validated: dict[str, Any] | None = None
    cost_s: dict[str, float] | None = None  # median seconds a trial, by state (trial_costs)


def finished_count(study: optuna.Study) -> int:
    return len(study.get_trials(deepcopy=False, states=FINISHED))


def trial_costs(study: optuna.Study) -> dict[str, float]:
    """Median seconds from start to end of the study's complete and of its pruned trials (all of
    them, earlier runs of the study included; workers running side by side each count their own)."""
    costs: dict[str, float] = {}
    for state in FINISHED:
        spans = [
            (t.datetime_complete - t.datetime_start).total_seconds()
            for t in study.get_trials(deepcopy=False, states=(state,))
            if t.datetime_start and t.datetime_complete
        ]
        if spans:
            costs[state.name.lower()] = statistics.median(spans)
    return costs


def _objective(
    study_def: StudyDef, trials_dir: Path, seeds: list[int], held: HeldStops, episodes: bool = False
) -> Callable[[optuna.Trial], float]:
    def objective(trial: optuna.Trial) -> float:
        with held.released():  # a stop from here on is inside Optuna's try: the trial is written FAIL
            trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
            if node := os.environ.get(NODE_ENV):
                trial.set_user_attr("node", node)
            try:
                return run_trial(study_def, trial, trials_dir, seeds, episodes)
            except CAUGHT as error:
                trial.set_user_attr("reason", f"{type(error).__name__}: {error}"[:500])
                raise

    return objective


class _InterruptedTrialLine(logging.Filter):
    """Optuna's "Trial N failed" warning for a Ctrl-C, as its one line without the traceback."""

    def filter(self, record: logging.LogRecord) -> bool:
        kind = record.exc_info[0] if record.exc_info else None
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            record.exc_info = None
        return True


_INTERRUPTED_TRIAL_LINE = _InterruptedTrialLine()  # one instance: addFilter keeps it once per process


PRUNERS = {
    "median": "the median rule over completed trials and running ones at the same step (default: "
    "with one worker exactly Optuna's MedianPruner; harness.tuning.pruning)",
    "completed-median": "Optuna's MedianPruner as is: completed trials only",
    "wilcoxon": "Optuna's WilcoxonPruner on each seed's selection episodes, paired by reset seed with the "
    "best trial's: a trial stops after a seed that is significantly worse (p < 0.1; objective: final)",
    "none": "no pruning",
}


def make_pruner(name: str, options: dict[str, int]) -> optuna.pruners.BasePruner:
    """The pruner ``--pruner name`` picks, with the study file's ``pruner:`` options (n_startup_trials
    5 and n_warmup_steps 2 unless it says otherwise)."""
    kwargs = {"n_startup_trials": 5, "n_warmup_steps": 2, **options}
    if name == "median":
        return PeerMedianPruner(**kwargs)
    if name == "completed-median":
        return optuna.pruners.MedianPruner(**kwargs)
    if name == "wilcoxon":  # its steps are episodes: the median rule's options do not apply
        return optuna.pruners.WilcoxonPruner(p_threshold=0.1)
    return optuna.pruners.NopPruner()


def worker(settings: TuneSettings, index: int) -> None:
    """One optimisation loop against the shared storage (a process of its own when --jobs > 1)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    logging.getLogger("optuna.study._optimize").addFilter(_INTERRUPTED_TRIAL_LINE)
    study_def = load_study(settings.method, settings.task)
    pruner = make_pruner(settings.pruner, study_def.pruner)
    study = optuna.create_study(
        study_name=settings.name,
        storage=settings.storage_handle(),
        direction="maximize",
        load_if_exists=True,
        sampler=optuna.samplers.TPESampler(seed=settings.seed + index),
        pruner=pruner,
    )
    remaining = settings.trials - finished_count(study)
    if remaining <= 0:
        return
    seeds = trial_seeds(settings.seeds_per_trial or study_def.seeds)
    with HeldStops() as held:  # no stop between a trial's creation and its objective, nor in its tell
        study.optimize(
            _objective(study_def, settings.study_dir / "trials", seeds, held, settings.pruner == "wilcoxon"),
            n_trials=remaining if settings.jobs == 1 else None,
            timeout=settings.timeout,
            callbacks=[optuna.study.MaxTrialsCallback(settings.trials, states=FINISHED)],
            catch=CAUGHT,
            show_progress_bar=False,  # the study's own bar (StudyProgress) counts env steps
        )


def _progress(settings: TuneSettings, study: optuna.Study, study_def: StudyDef) -> StudyProgress:
    seeds = settings.seeds_per_trial or study_def.seeds
    steps = int(study_def.budget["timesteps"])
    return StudyProgress(
        study, settings.study_dir / "trials", settings.trials, seeds, steps, settings.progress
    )


def _workers(settings: TuneSettings, study: optuna.Study, study_def: StudyDef) -> list[str]:
    """--jobs workers (local processes, or Ray tasks with --ray) with a progress bar over the shared
    study; returns their failures."""
    bar = _progress(settings, study, study_def)
    failures: list[str] = []
    tick = bar.tick

    preloaded = False

    def on_event(event: Event) -> None:
        nonlocal preloaded
        if event.kind not in ("start", "done"):
            failures.append(f"{event.key}: {event.detail or event.kind}")
        elif event.kind == "done" and not preloaded:  # a core is free while the last trials run
            preload()
            preloaded = True

    try:
        if settings.ray is not None:
            failures += tune_on_ray(worker, settings, settings.jobs, settings.ray, tick)
        else:
            tasks = [Task(f"worker-{index}", worker, (settings, index)) for index in range(settings.jobs)]
            # Forked workers share this process's imports (about 3 s each otherwise); a database
            # storage's open connections must not be shared, so RDB studies spawn.
            start = "fork" if is_journal(settings.storage) and can_fork() else "spawn"
            run_tasks(tasks, settings.jobs, on_event, tick, start)
        tick()
    finally:
        bar.close()
    return failures


def run_study(settings: TuneSettings) -> StudyOutcome:
    """Run the study to ``settings.trials`` finished trials, then write its outputs."""
    import torch

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study_def = load_study(settings.method, settings.task)
    if settings.pruner == "wilcoxon" and study_def.objective != "final":
        raise HarnessError(
            f"{study_def.source}: --pruner wilcoxon pairs final episodes; it needs trial.objective: final"
        )
    # the study file's known good configurations, then --enqueue's; checked before any write
    queued = [enqueued_params(study_def, name) for name in (*study_def.enqueue, *settings.enqueue)]
    if settings.ray is not None:
        check_cluster_storage(settings.ray, is_journal(settings.storage))  # before any storage is opened
    storage = settings.storage_handle()
    study = optuna.create_study(
        study_name=settings.name, storage=storage, direction="maximize", load_if_exists=True
    )
    for params in queued:  # before any worker samples; params the study already tried are skipped
        study.enqueue_trial(params, skip_if_exists=True)
    where = redact(settings.storage) if settings.storage else settings.study_dir / "journal.log"
    done = finished_count(study)
    print(
        f"study {settings.name}: {done} of {settings.trials} trials finished; storage {where}; "
        f"sampler seed {settings.seed}; validation: {settings.validate or 'off'}"
    )
    start = time.perf_counter()
    failures: list[str] = []
    if settings.jobs == 1 and settings.ray is None:
        torch.set_num_threads(threads_per_worker(1))
        bar = _progress(settings, study, study_def)
        try:
            with bar.ticking():
                worker(settings, 0)
        finally:
            bar.close()
    else:
        failures = _workers(settings, study, study_def)
    if still := settle_running(study, storage):
        print(f"study {settings.name}: {still} trials still marked running (their workers keep beating)")
    trials = study.get_trials(deepcopy=False)
    counts = {state.name.lower(): sum(t.state == state for t in trials) for state in TrialState}
    best = write_outputs(study, study_def, settings.study_dir)
    validated = None
    if settings.validate and not failures:
        from harness.tuning.validation import VALIDATION_SEEDS, validate_top_trials  # scipy: when used

        chosen = validate_top_trials(
            study, study_def, settings.study_dir, settings.validate, settings.jobs, settings.progress
        )
        validated = {
            "trial": chosen.trial,
            "seeds": VALIDATION_SEEDS,
            "walls": chosen.walls,
            "solved": chosen.solved,
            "scores": chosen.scores,
            "worst": chosen.worst,
            "mean": chosen.mean,
        }
    wall = time.perf_counter() - start
    return StudyOutcome(finished_count(study), counts, wall, best, failures, validated, trial_costs(study))


def enqueued_params(study_def: StudyDef, experiment: str) -> dict[str, Any]:
    """The study params of ``experiment``: every value that takes effect in it (defaults included, as
    its run's config.yaml shows them), its ``provenance.params`` (a tuned row or a best.yaml) over
    those, e.g. to start a study from the configuration it must beat or from an earlier study's pick."""
    raw, path = load_raw(experiment)
    config = resolve(raw, str(path), path.stem).to_dict()
    provenance = config.pop("provenance", None) or {}
    overrides = {
        f"{section}.{key}": value
        for section, values in config.items()
        if isinstance(values, dict)
        for key, value in values.items()
    }
    if isinstance(provenance.get("params"), dict):
        overrides.update(provenance["params"])
    return space_params(study_def, overrides, f"--enqueue {experiment} ({path})")
