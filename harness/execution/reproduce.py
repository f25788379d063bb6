"""The reproduce matrix as a library: its jobs, running them on local workers or Ray, then the report.

The command is ``python -m harness.reproduce``."""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from harness.config.experiment import (
    Experiment,
    list_experiments,
    load_experiment,
    load_raw,
    read_run_config,
    resolve,
)
from harness.core.errors import HarnessError
from harness.core.tasks import PAPER_TASK, TASKS
from harness.execution.cluster import connect, run_jobs_on_ray
from harness.execution.pool import Task, run_tasks
from harness.execution.progress import MatrixProgress, Workload
from harness.runfolder.data import training_seconds
from harness.runfolder.status import is_finished, read_status
from harness.training.build import check_device

MATRIX_GROUPS = ("paper", "comparison", "zoo", "tuned")
FALLBACK_ESTIMATE_S = 120.0  # an experiment without estimate_s and without finished runs
QUICK_ESTIMATE_S = 6.0
TEST_S = 5.0  # the 100 test episodes, added to a finished run's training time
# --quick: (episodes, timesteps, learning_starts) caps; pixel frames cost ~2 ms each to render
QUICK_CAPS = {"state": (25, 4000, 200), "pixels": (5, 2000, 100)}
QUICK_TEST_EPISODES = 10


@dataclass(frozen=True)
class Job:
    experiment: str
    seed: int
    run_dir: Path
    overrides: tuple[str, ...] = ()
    video: bool = False
    device: str = "cpu"
    estimate_s: float = FALLBACK_ESTIMATE_S
    budget: Workload = field(default_factory=lambda: Workload("episodes", 0))
    # Also test a fast-renderer pixel run on pygame's frames (the matrix's runs; not validation's)
    other_renderer: bool = False

    @property
    def key(self) -> str:
        return f"{self.experiment}/seed-{self.seed}"

    def moved(self, run_dir: Path) -> Job:
        """The same job, training into ``run_dir`` (a Ray task's scratch folder)."""
        return dataclasses.replace(self, run_dir=run_dir)


@dataclass(frozen=True)
class ReproduceSettings:
    """What ``make reproduce`` runs: the CLI's options, typed."""

    seeds: int = 5
    pixel_seeds: int = 1
    only: tuple[str, ...] = ()
    jobs: int = field(default_factory=lambda: os.cpu_count() or 1)
    quick: bool = False
    runs_dir: Path | None = None
    results_dir: Path | None = None
    device: str = "cpu"
    progress: bool = True
    ray: str | None = None  # a Ray cluster address: each run a task there (harness.execution.cluster)
    ray_cpus: int = 1  # CPUs (torch threads) each run's task asks for on Ray
    overrides: tuple[str, ...] = ()  # --set KEY=VALUE for every experiment of the matrix
    task: str = "cartpole"  # whose rows the matrix holds: a key of harness.core.tasks.TASKS, or all

    def __post_init__(self) -> None:
        if self.seeds < 1 or self.pixel_seeds < 0 or self.jobs < 1:
            raise HarnessError("--seeds and --jobs must be at least 1, --pixel-seeds at least 0")
        if self.task != "all" and self.task not in TASKS:
            raise HarnessError(f"--task must be one of {', '.join(TASKS)} or all, got {self.task!r}")
        check_device(self.device)
        for option, path in (("--runs-dir", self.runs), ("--results-dir", self.results)):
            if path.exists() and not path.is_dir():
                raise HarnessError(f"{option} {path} is a file; give a folder")

    @property
    def env_ids(self) -> tuple[str, ...]:
        """The env ids of ``--task``'s rows."""
        return tuple(TASKS.values()) if self.task == "all" else (TASKS[self.task],)

    @property
    def runs(self) -> Path:
        return self.runs_dir or Path("runs-quick" if self.quick else "runs")

    @property
    def results(self) -> Path:
        return self.results_dir or Path("results-quick" if self.quick else "results")


@dataclass
class Outcome:
    jobs: list[Job]
    skipped: int
    failures: list[str]
    wall_s: float
    summary: pd.DataFrame


def quick_overrides(config: Experiment) -> tuple[str, ...]:
    """Budgets capped so that the whole pipeline runs in minutes: a smoke test, not a result."""
    episodes, timesteps, starts = QUICK_CAPS["pixels" if config.pixels else "state"]
    overrides = [f"test.episodes={QUICK_TEST_EPISODES}"]
    if config.budget.episodes:
        overrides.append(f"budget.episodes={min(config.budget.episodes, episodes)}")
    if config.budget.timesteps:
        overrides.append(f"budget.timesteps={min(config.budget.timesteps, timesteps)}")
    if config.algo.get("learning_starts", 0) > starts:
        overrides.append(f"algo.learning_starts={starts}")
    return tuple(overrides)


def _names(only: tuple[str, ...]) -> list[str]:
    known = list_experiments()
    unknown = [name for name in only if name not in known]
    if unknown:
        raise HarnessError(f"--only: unknown experiment {unknown[0]!r}; known: {', '.join(known)}")
    return list(only) if only else known


def matrix(settings: ReproduceSettings) -> list[Job]:
    """The runs to do: each experiment of the matrix groups on ``--task``'s tasks (or ``--only``) x its
    seeds."""
    jobs = []
    for name in _names(settings.only):
        raw, path = load_raw(name)  # another task's row is not resolved: its env may need a missing package
        if not settings.only and (raw.get("env") or {}).get("id", PAPER_TASK) not in settings.env_ids:
            continue
        config = resolve(raw, str(path), path.stem)  # load_experiment(name), from the mapping read once
        if not settings.only and config.group not in MATRIX_GROUPS:
            continue
        overrides = (*(quick_overrides(config) if settings.quick else ()), *settings.overrides)
        estimate = QUICK_ESTIMATE_S if settings.quick else config.estimate_s or FALLBACK_ESTIMATE_S
        budget = load_experiment(name, overrides).budget if overrides else config.budget
        counted = (
            Workload("episodes", budget.episodes)
            if budget.episodes
            else Workload("timesteps", budget.timesteps or 0)
        )
        for seed in range(settings.pixel_seeds if config.pixels else settings.seeds):
            run_dir = settings.runs / name / f"seed-{seed}"
            jobs.append(
                Job(
                    name,
                    seed,
                    run_dir,
                    overrides,
                    seed == 0,
                    settings.device,
                    estimate,
                    counted,
                    other_renderer=True,
                )
            )
    return jobs


def estimate_s(job: Job, quick: bool) -> float:
    """Expected seconds for ``job``: the median of finished runs of the same experiment, else its YAML's."""
    if quick:
        return job.estimate_s
    walls = sorted(
        seconds + TEST_S
        for run_dir in job.run_dir.parent.glob("seed-*")
        if read_status(run_dir) == "done" and (seconds := training_seconds(run_dir)) is not None
    )
    return walls[len(walls) // 2] if walls else job.estimate_s


def run_job(job: Job) -> None:
    """Train (unless finished) and test one run, in a worker process.

    With ``job.other_renderer``, a run trained on the fast renderer (as its config.yaml says) is also
    tested on pygame's frames (test-pygame.json), first, so that test.json, the finished-run mark,
    comes last.
    """
    from harness.training.evaluate import evaluate
    from harness.training.train import train

    if read_status(job.run_dir) != "done":
        config = load_experiment(job.experiment, job.overrides)
        train(config, job.seed, job.run_dir, progress_bar=False, device=job.device)
    if job.other_renderer:
        trained, _ = read_run_config(job.run_dir / "config.yaml")
        if trained.pixels and trained.env.renderer != "pygame":
            evaluate(job.run_dir, device=job.device, renderer="pygame")
    evaluate(job.run_dir, video=job.video, device=job.device)


def run_jobs(
    jobs: list[Job],
    workers: int,
    estimates: dict[str, float],
    progress: bool = True,
    ray: str | None = None,
    ray_cpus: int = 1,
) -> list[str]:
    """Run ``jobs`` (longest first) on ``workers`` processes, or as tasks on the Ray cluster at ``ray``,
    with one progress bar; returns the failures."""
    ordered = sorted(jobs, key=lambda job: -estimates[job.key])  # a shorter tail
    bar = MatrixProgress(
        [job.key for job in ordered],
        {job.key: job.run_dir for job in jobs},
        {job.key: job.budget for job in jobs},
        estimates,
        enabled=progress,
    )
    try:
        if ray is not None:
            run_jobs_on_ray(run_job, ordered, ray, bar.on_event, bar.tick, ray_cpus)
        else:
            run_tasks([Task(job.key, run_job, (job,)) for job in ordered], workers, bar.on_event, bar.tick)
    finally:
        bar.close()
    return bar.failures


def run(settings: ReproduceSettings) -> Outcome:
    """Train and test every missing run of the matrix, then write the report."""
    from harness.reporting.report import report

    if settings.ray is not None:
        connect(settings.ray)  # a bad address or a missing Ray: one line, before anything runs
    jobs = matrix(settings)
    todo = [job for job in jobs if not is_finished(job.run_dir)]
    estimates = {job.key: estimate_s(job, settings.quick) for job in todo}
    workers = min(settings.jobs, max(1, len(todo)))
    eta = max(sum(estimates.values()) / workers, max(estimates.values(), default=0.0))
    print(
        f"{len(jobs)} runs ({len(jobs) - len(todo)} already finished), {workers} workers: "
        f"estimated {eta / 60:.1f} min",
        flush=True,
    )
    start = time.perf_counter()
    failures = (
        run_jobs(todo, workers, estimates, settings.progress, settings.ray, settings.ray_cpus) if todo else []
    )
    wall = time.perf_counter() - start
    print(f"runs finished in {wall / 60:.1f} min (estimated {eta / 60:.1f} min at the start)", flush=True)
    return Outcome(jobs, len(jobs) - len(todo), failures, wall, report(settings.runs, settings.results))
