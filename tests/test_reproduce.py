"""make reproduce: the quick pipeline, resuming after SIGINT and SIGKILL, the report's statistics."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from harness.report import iqm, mean_ci
from harness.rundir import read_status

COMMAND = ["--quick", "--only", "dqn-initial", "ppo", "--seeds", "2", "--jobs", "1"]
RUNS = [f"{exp}/seed-{seed}" for exp in ("dqn-initial", "ppo") for seed in (0, 1)]


def default_sigint() -> None:
    """SIGINT back to its default in the child, even when the tests run under a shell that ignores it
    (a background job without job control), so that the Ctrl-C test sees what a terminal user sees."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def reproduce(base: Path, *extra: str, **popen) -> subprocess.Popen:
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    args = [
        sys.executable,
        "-m",
        "harness.reproduce",
        *COMMAND,
        "--runs-dir",
        str(base / "runs"),
        "--results-dir",
        str(base / "results"),
        *extra,
    ]
    popen.setdefault("preexec_fn", default_sigint)
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **popen)


def finish(process: subprocess.Popen) -> tuple[int, str, str]:
    out, err = process.communicate(timeout=600)
    return process.returncode, out, err


def comparable(results: Path) -> pd.DataFrame:
    return pd.read_csv(results / "summary.csv").drop(columns=["wall_s"])


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("uninterrupted")
    code, out, err = finish(reproduce(base))
    assert code == 0, err
    assert "estimated" in out
    return base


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


@pytest.mark.parametrize("how", ["sigint", "sigkill"])
def test_interrupted_reproduce_resumes_to_the_same_summary(tmp_path, uninterrupted, how):
    process = reproduce(tmp_path, start_new_session=True)
    wait_until_partway(tmp_path, process)
    if how == "sigint":
        process.send_signal(signal.SIGINT)
        code, _, err = finish(process)
        assert code == 130, err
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


def test_ci_and_iqm_match_scipy():
    scores = np.array([120.0, 480.0, 500.0, 210.0, 333.0])
    expected = stats.bootstrap(
        (scores,),
        np.mean,
        confidence_level=0.95,
        n_resamples=10_000,
        method="percentile",
        rng=np.random.default_rng(0),
    ).confidence_interval
    assert mean_ci(scores) == pytest.approx((expected.low, expected.high))
    assert expected.low < scores.mean() < expected.high
    assert iqm(scores) == pytest.approx(np.mean([210.0, 333.0, 480.0]))  # middle 50% of 5: trim 1 each side
    assert mean_ci(np.array([500.0, 500.0, 500.0])) == (500.0, 500.0)
    assert all(np.isnan(mean_ci(np.array([42.0]))))


def test_report_and_reproduce_have_help():
    for module in ("harness.reproduce", "harness.report"):
        result = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True)
        assert result.returncode == 0 and "usage:" in result.stdout
