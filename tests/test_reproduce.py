"""make reproduce: the quick pipeline, resuming after SIGINT and SIGKILL, the report's statistics."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from harness.config.experiment import list_experiments, load_experiment
from harness.core.stats import iqm, mean_ci
from harness.execution.pool import Event
from harness.execution.progress import MatrixProgress, Workload
from harness.execution.reproduce import ReproduceSettings, estimate_s, matrix, quick_overrides
from harness.runfolder.status import read_status
from tests.quick_run import comparable, finish, reproduce

RUNS = [f"{exp}/seed-{seed}" for exp in ("dqn-initial", "ppo") for seed in (0, 1)]


@pytest.mark.slow
def test_quick_run_produces_the_table_and_figures(uninterrupted):
    summary = pd.read_csv(uninterrupted / "results" / "summary.csv")
    assert list(summary["experiment"]) == ["dqn-initial", "ppo"]
    assert {"ci_low", "ci_high", "iqm", "per_seed", "frac_500", "episodes_to_500"} <= set(summary.columns)
    assert (summary["seeds"] == 2).all() and (summary["ci_low"] <= summary["mean"]).all()
    assert (summary["mean"] <= summary["ci_high"]).all()
    markdown = (uninterrupted / "results" / "RESULTS.md").read_text()
    assert "95% CI" in markdown and "| dqn-initial | 113.54 |" in markdown and ".mp4" in markdown
    for figure in ("loss", "score", "q_value", "reward", "accuracy", "performance_profile"):
        assert (uninterrupted / "results" / "figures" / f"{figure}.png").stat().st_size > 5000
    assert list((uninterrupted / "runs" / "ppo" / "seed-0" / "videos").glob("*.mp4"))
    assert not (uninterrupted / "runs" / "ppo" / "seed-1" / "videos").exists()


def wait_until_partway(base: Path, process: subprocess.Popen) -> None:
    """Until one run is finished (trained and tested) and the next one is training."""
    deadline = time.time() + 300
    while True:
        finished = [(base / "runs" / run / "test.json").is_file() for run in RUNS]
        training = [read_status(base / "runs" / run) == "running" for run in RUNS]
        if any(finished) and any(training):
            return
        assert process.poll() is None, process.communicate()
        assert time.time() < deadline
        time.sleep(0.05)


def mtimes(base: Path, runs: list[str]) -> dict[str, int]:
    return {
        str(p): p.stat().st_mtime_ns for run in runs for p in (base / "runs" / run).rglob("*") if p.is_file()
    }


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a shell's background job (nohup ... &)


@pytest.mark.slow
@pytest.mark.parametrize("how", ["sigint", "sigterm", "sigkill"])
def test_interrupted_reproduce_resumes_to_the_same_summary(tmp_path, uninterrupted, how):
    """Ctrl-C; a scheduler's SIGTERM to a background run (SIGINT ignored); a kill: each resumes."""
    extra = {"preexec_fn": _ignore_sigint} if how == "sigterm" else {}
    process = reproduce(tmp_path, start_new_session=True, **extra)
    wait_until_partway(tmp_path, process)
    if how in ("sigint", "sigterm"):
        process.send_signal(signal.SIGINT if how == "sigint" else signal.SIGTERM)
        code, _, err = finish(process)
        assert code == (130 if how == "sigint" else 143), err
        assert "re-run the same command to resume" in err
        states = [read_status(tmp_path / "runs" / run) for run in RUNS]
        assert "failed" in states  # the run in progress was marked as interrupted
    else:
        os.killpg(process.pid, signal.SIGKILL)
        finish(process)
        states = [read_status(tmp_path / "runs" / run) for run in RUNS]
        assert "running" in states  # stale: nobody is left to finish it
    done = [run for run, state in zip(RUNS, states, strict=True) if state == "done"]
    assert 1 <= len(done) < len(RUNS)
    before = mtimes(tmp_path, done)

    code, out, err = finish(reproduce(tmp_path))
    assert code == 0, err
    assert f"({len(done)} already finished)" in out
    assert mtimes(tmp_path, done) == before  # finished runs were not re-run
    pd.testing.assert_frame_equal(comparable(tmp_path / "results"), comparable(uninterrupted / "results"))


def test_unknown_experiment_is_one_line_and_exit_2(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "harness.reproduce",
            "--only",
            "no-such-exp",
            "--runs-dir",
            str(tmp_path / "runs"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "no-such-exp" in result.stderr
    assert not (tmp_path / "runs").exists()


def test_ci_is_the_exact_bootstrap_percentile_interval_and_iqm_the_middle_half():
    """Five seeds have 5**5 equally likely resamples; their means' 2.5% and 97.5% quantiles are the
    exact percentile interval, which 10,000 random resamples must hit within one grid step (20)."""
    scores = np.array([100.0, 200.0, 300.0, 400.0, 500.0])
    resampled = np.array([np.mean(draw) for draw in itertools.product(scores, repeat=5)])
    exact = np.quantile(resampled, [0.025, 0.975])
    assert tuple(exact) == (180.0, 420.0)
    low, high = mean_ci(scores)
    assert abs(low - 180.0) <= 20 and abs(high - 420.0) <= 20
    assert iqm(np.array([120.0, 480.0, 500.0, 210.0, 333.0])) == pytest.approx(341.0)  # (210+333+480)/3
    assert iqm(np.array([0.0, 10.0, 20.0, 30.0])) == pytest.approx(15.0)  # the middle two
    assert mean_ci(np.array([500.0, 500.0, 500.0])) == (500.0, 500.0)
    assert all(np.isnan(mean_ci(np.array([42.0]))))


def test_matrix_is_the_grouped_experiments_times_their_seeds(tmp_path):
    settings = ReproduceSettings(seeds=3, pixel_seeds=2, runs_dir=tmp_path)
    jobs = matrix(settings)
    groups = {name: load_experiment(name) for name in list_experiments()}
    grouped = ("paper", "comparison", "zoo", "tuned")
    state = [
        n for n, c in groups.items() if c.group in grouped and not c.pixels and c.env.id == "CartPole-v1"
    ]
    pixel = [n for n, c in groups.items() if c.group in grouped and c.pixels]
    assert sorted(pixel) == ["cnn-dqn", "pixel-ppo"]
    assert {groups[name].group for name in ("cnn-dqn-stack", "cnn-ppo")} == {"extra"}  # --only runs them
    assert len(state) == 16
    assert len(jobs) == 16 * 3 + 2 * 2
    assert all(job.other_renderer for job in jobs)  # the matrix's fast-renderer runs are tested on pygame too
    assert [job.key for job in jobs if job.experiment == "ddqn-v2"] == [f"ddqn-v2/seed-{s}" for s in range(3)]
    assert [job.video for job in jobs if job.experiment == "ddqn-v2"] == [True, False, False]
    assert {job.run_dir for job in jobs if job.experiment == "ppo"} == {
        tmp_path / "ppo" / f"seed-{s}" for s in range(3)
    }
    assert next(job for job in jobs if job.experiment == "dqn-v2").estimate_s == 90
    only = matrix(ReproduceSettings(seeds=2, pixel_seeds=0, only=("ppo", "cnn-ppo"), runs_dir=tmp_path))
    assert [job.key for job in only] == ["ppo/seed-0", "ppo/seed-1"]


def test_quick_overrides_cap_budgets_and_learning_starts():
    assert quick_overrides(load_experiment("dqn-initial")) == (
        "test.episodes=10",
        "budget.episodes=25",  # 100 -> 25
        "algo.learning_starts=200",  # 999 -> 200
    )
    assert quick_overrides(load_experiment("ppo")) == ("test.episodes=10", "budget.timesteps=4000")
    assert quick_overrides(load_experiment("cnn-dqn")) == (
        "test.episodes=10",
        "budget.episodes=5",
        "algo.learning_starts=100",
    )
    assert quick_overrides(load_experiment("ppo-tuned", ["budget.timesteps=3000"])) == (
        "test.episodes=10",
        "budget.timesteps=3000",  # already under the cap
    )


def test_estimate_is_the_median_of_finished_runs_read_by_column_name(tmp_path):
    job = matrix(ReproduceSettings(seeds=1, only=("dqn-initial",), runs_dir=tmp_path))[0]
    assert estimate_s(job, quick=False) == 25  # the YAML's estimate_s: no runs yet
    for seed, wall in enumerate((10.0, 30.0, 20.0)):
        run_dir = tmp_path / "dqn-initial" / f"seed-{seed + 1}"
        run_dir.mkdir(parents=True)
        (run_dir / "status").write_text("done\n")
        # wall_s is not the last column here: it must be found by name
        (run_dir / "episodes.csv").write_text(f"episode,wall_s,score\n1,1.0,20\n2,{wall},30\n")
    assert estimate_s(job, quick=False) == 20.0 + 5.0  # median training time + the test


@pytest.mark.slow
def test_report_and_reproduce_have_help():
    for module in ("harness.reproduce", "harness.report"):
        result = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True)
        assert result.returncode == 0 and "usage:" in result.stdout


def test_progress_counts_finished_runs_whole_and_running_ones_by_their_budget_share(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    second.mkdir()
    (second / "episodes.csv").write_text("episode,timesteps,score,wall_s\n1,20,20,0.1\n2,50,30,0.2\n3,7")
    progress = MatrixProgress(
        ["first", "second"],
        {"first": first, "second": second},
        {"first": Workload("episodes", 10), "second": Workload("timesteps", 200)},
        {"first": 30.0, "second": 100.0},
        enabled=False,
    )
    progress.on_event(Event("start", "first"))
    progress.on_event(Event("start", "second"))
    assert progress.work_done() == 100.0 * 50 / 200  # the cut last row is not counted
    (first / "episodes.csv").write_text("episode,timesteps,score,wall_s\n1,20,20,0.1\n2,50,30,0.2\n")
    assert progress.work_done() == 30.0 * 2 / 10 + 25.0
    progress.on_event(Event("done", "first"))
    assert progress.work_done() == 30.0 + 25.0
    progress.on_event(Event("failed", "second", "ValueError: boom"))
    assert progress.work_done() == 130.0 and progress.failures == ["second: ValueError: boom"]
    assert progress.finished == 2
    assert matrix(ReproduceSettings(seeds=1, only=("ppo", "dqn-initial"), quick=True))[1].budget == Workload(
        "episodes", 25
    )


def test_a_workers_second_sigint_cannot_break_into_the_record_of_the_first():
    """A worker's first SIGINT stops its task; the second (Ctrl-C reaches a worker from its process
    group and again from the parent's forward) is ignored, so the task's record of the stop (Optuna's
    FAIL, a run's failed status) is written whole."""
    script = textwrap.dedent(
        """
        import os, signal, sys, time
        from harness.execution.pool import _interrupt_once
        signal.signal(signal.SIGINT, _interrupt_once)
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
            print("not stopped")
        except KeyboardInterrupt:
            os.kill(os.getpid(), signal.SIGINT)  # the second one, while the stop is being recorded
            time.sleep(0.2)
            print("recorded")
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["recorded"] and "Traceback" not in done.stderr


def test_reproduce_set_reaches_every_job_and_is_validated():
    jobs = matrix(ReproduceSettings(seeds=2, only=("dqn-initial",), overrides=("algo.compile=true",)))
    assert [job.overrides for job in jobs] == [("algo.compile=true",)] * 2
    assert load_experiment("dqn-initial", jobs[0].overrides).algo["compile"] is True
