"""``python -m harness.reproduce`` (``make reproduce``): every experiment x seeds, resumable, then the report.

Runs go through a pool of ``--jobs`` worker processes (default: the number of cores), each with
cores/jobs torch threads. Each run is trained, then tested on 100 held-out seeds (a video for seed
0). Finished runs are skipped on a re-run; Ctrl-C marks the interrupted runs failed, and a killed
run (status still ``running``) is restarted by the next run. Finally ``harness.report`` builds
results/ from the run folders.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from harness.config import list_experiments, load_experiment
from harness.envs import is_pixel
from harness.errors import ArgumentParser, HarnessError, run_cli
from harness.rundir import read_status

PAPER = ("dqn-initial", "ddqn-initial", "dueling-initial", "cnn-dqn", "dqn-v2", "ddqn-v2", "ppo")
COMPARISON = ("ppo-sb3", "ppo-zoo", "dqn-zoo", "qrdqn-zoo", "trpo-zoo", "cnn-dqn-stack", "cnn-ppo")
# Seconds per run on the 2-core reference machine at one torch thread, used until runs of our own exist.
ESTIMATE_S = {
    "dqn-initial": 25,
    "ddqn-initial": 30,
    "dueling-initial": 35,
    "dqn-v2": 90,
    "ddqn-v2": 35,
    "ppo": 40,
    "ppo-sb3": 45,
    "ppo-zoo": 40,
    "dqn-zoo": 80,
    "qrdqn-zoo": 90,
    "trpo-zoo": 60,
    "cnn-dqn": 2500,
    "cnn-dqn-stack": 2100,
    "cnn-ppo": 3100,
}
QUICK_ESTIMATE_S = 6


@dataclass(frozen=True)
class Job:
    experiment: str
    seed: int
    run_dir: Path
    overrides: tuple[str, ...] = ()
    video: bool = False
    device: str = "cpu"

    @property
    def key(self) -> str:
        return f"{self.experiment}/seed-{self.seed}"


def quick_overrides(config: dict[str, Any]) -> tuple[str, ...]:
    """Budgets shrunk so that the whole pipeline runs in minutes: a smoke test, not a result."""
    overrides = ["test.episodes=10"]
    budget, algo = config["budget"], config["algo"]
    # Pixel runs cost ~2 ms a frame to render, and a paper-CNN gradient step about a second.
    episodes, timesteps, starts = (5, 2000, 100) if is_pixel(config) else (25, 4000, 200)
    if budget.get("episodes"):
        overrides.append(f"budget.episodes={min(budget['episodes'], episodes)}")
    if budget.get("timesteps"):
        overrides.append(f"budget.timesteps={min(budget['timesteps'], timesteps)}")
    if algo.get("learning_starts", 0) > starts:
        overrides.append(f"algo.learning_starts={starts}")
    return tuple(overrides)


def matrix(
    only: list[str] | None, seeds: int, pixel_seeds: int, quick: bool, runs_dir: Path, device: str = "cpu"
) -> list[Job]:
    """The runs to do: paper experiments, comparison rows and the tuned rows that exist, x seeds."""
    known = set(list_experiments())
    if only:
        unknown = [name for name in only if name not in known]
        if unknown:
            raise HarnessError(
                f"--only: unknown experiment {unknown[0]!r}; known: {', '.join(sorted(known))}"
            )
        names = only
    else:
        tuned = sorted(name for name in known if name.endswith("-tuned"))
        names = [name for name in (*PAPER, *COMPARISON, *tuned) if name in known]
    jobs = []
    for name in names:
        config = load_experiment(name)
        overrides = quick_overrides(config) if quick else ()
        for seed in range(pixel_seeds if is_pixel(config) else seeds):
            run_dir = runs_dir / name / f"seed-{seed}"
            jobs.append(Job(name, seed, run_dir, overrides, video=seed == 0, device=device))
    return jobs


def is_finished(job: Job) -> bool:
    return read_status(job.run_dir) == "done" and (job.run_dir / "test.json").is_file()


def estimate_s(job: Job, quick: bool) -> float:
    """Expected seconds for ``job``: the median of finished runs of the same experiment, else the table."""
    if quick:
        return QUICK_ESTIMATE_S
    walls = []
    for episodes in job.run_dir.parent.glob("seed-*/episodes.csv"):
        if read_status(episodes.parent) == "done":
            lines = episodes.read_text().strip().splitlines()
            if len(lines) > 1:
                walls.append(float(lines[-1].rsplit(",", 1)[-1]) + 5)  # + the test episodes
    return sorted(walls)[len(walls) // 2] if walls else ESTIMATE_S.get(job.experiment, 120)


def run_job(job: Job) -> None:
    """Train (unless finished) and test one run, in a worker process."""
    from harness.evaluate import evaluate
    from harness.train import train

    if read_status(job.run_dir) != "done":
        config = load_experiment(job.experiment, job.overrides)
        train(config, job.seed, job.run_dir, progress_bar=False, device=job.device)
    evaluate(job.run_dir, video=job.video, device=job.device)


def _exit_with_parent(parent: int) -> None:
    """Workers end when the parent dies (a SIGKILL to it must not leave runs going on)."""
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def _worker(jobs: Any, results: Any, threads: int, parent: int) -> None:
    import torch

    torch.set_num_threads(threads)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    while (job := jobs.get()) is not None:
        results.put(("start", job.key, None))
        try:
            run_job(job)
            results.put(("done", job.key, None))
        except KeyboardInterrupt:
            results.put(("interrupted", job.key, None))
            return
        except Exception as error:  # the run folder's status holds the reason too
            results.put(("failed", job.key, f"{type(error).__name__}: {error}"))


def run_pool(jobs: list[Job], workers: int, estimates: dict[str, float]) -> list[str]:
    """Run ``jobs`` on ``workers`` processes with one progress bar; returns the failures."""
    context = mp.get_context("spawn")
    job_queue, results = context.Queue(), context.Queue()
    for job in sorted(jobs, key=lambda j: -estimates[j.key]):  # longest first: a shorter tail
        job_queue.put(job)
    threads = max(1, (os.cpu_count() or 1) // workers)
    processes = [
        context.Process(target=_worker, args=(job_queue, results, threads, os.getpid()))
        for _ in range(workers)
    ]
    for process in processes:
        job_queue.put(None)
        process.start()
    running: set[str] = set()
    failures: list[str] = []
    bar = tqdm(total=len(jobs), unit="run", dynamic_ncols=True)
    try:
        while bar.n < len(jobs):
            try:
                kind, key, detail = results.get(timeout=1.0)
            except queue.Empty:
                if not any(p.is_alive() for p in processes):
                    raise HarnessError("all workers stopped before the runs were done") from None
                continue
            if kind == "start":
                running.add(key)
            else:
                running.discard(key)
                bar.update(1)
                if kind != "done":
                    failures.append(f"{key}: {detail or kind}")
            bar.set_postfix_str(", ".join(sorted(running))[:60])
    except KeyboardInterrupt:
        for process in processes:
            if process.is_alive() and process.pid:
                os.kill(process.pid, signal.SIGINT)  # each marks its run "failed: interrupted"
        for process in processes:
            process.join(timeout=30)
        bar.close()
        raise
    bar.close()
    for process in processes:
        process.join(timeout=30)
    return failures


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.reproduce", description=__doc__)
    parser.add_argument("--seeds", type=int, default=5, help="seeds per state-based experiment (default 5)")
    parser.add_argument(
        "--pixel-seeds",
        type=int,
        default=1,
        help="seeds per pixel experiment (default 1: one cnn-dqn run costs ~30 min on 2 cores)",
    )
    parser.add_argument("--only", nargs="+", metavar="EXP", help="just these experiments")
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: cores)"
    )
    parser.add_argument("--quick", action="store_true", help="tiny budgets: the whole pipeline in minutes")
    parser.add_argument(
        "--runs-dir", type=Path, help="run folders (default runs/, or runs-quick/ with --quick)"
    )
    parser.add_argument("--results-dir", type=Path, help="report folder (default results/, results-quick/)")
    parser.add_argument(
        "--device", default="cpu", help="torch device: cpu (default), cuda, or auto (CUDA if present)"
    )
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.pixel_seeds < 0 or args.jobs < 1:
        raise HarnessError("--seeds and --jobs must be at least 1, --pixel-seeds at least 0")
    suffix = "-quick" if args.quick else ""
    runs_dir = args.runs_dir or Path(f"runs{suffix}")
    results_dir = args.results_dir or Path(f"results{suffix}")
    jobs = matrix(args.only, args.seeds, args.pixel_seeds, args.quick, runs_dir, args.device)
    todo = [job for job in jobs if not is_finished(job)]
    estimates = {job.key: estimate_s(job, args.quick) for job in todo}
    workers = min(args.jobs, max(1, len(todo)))
    longest = max(estimates.values(), default=0.0)
    eta = max(sum(estimates.values()) / workers, longest)
    print(
        f"{len(jobs)} runs ({len(jobs) - len(todo)} already finished), {workers} workers: "
        f"estimated {eta / 60:.1f} min",
        flush=True,
    )
    start = time.perf_counter()
    try:
        failures = run_pool(todo, workers, estimates) if todo else []
    except KeyboardInterrupt:
        print(
            "interrupted: the runs in progress are marked failed; re-run the same command to resume",
            file=sys.stderr,
        )
        return 130
    wall = time.perf_counter() - start
    print(f"runs finished in {wall / 60:.1f} min", flush=True)
    from harness.report import report

    summary = report(runs_dir, results_dir)
    print(summary[["experiment", "paper_score", "seeds", "mean", "ci_low", "ci_high"]].to_string(index=False))
    print(f"report: {results_dir / 'RESULTS.md'}")
    if failures:
        print("failed runs (see their status files):\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.reproduce", main))
