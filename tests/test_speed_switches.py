"""The speed machinery's off switches (``HARNESS_SPEED_OFF``): each one hands the job back to the
library, and the library's run learns the same episodes bit for bit."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch as th

from bench.same_episodes import compare
from custom_policies import speed
from custom_policies.dqn.policies import dense_layers
from custom_policies.speed.adam import FlatAdam
from custom_policies.speed.rmsprop import ChunkedRMSprop
from tests.conftest import build

ROOT = Path(__file__).resolve().parent.parent


def test_the_switch_reads_names_and_all(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(speed.SWITCH, "flat, written")
    assert not speed.enabled("flat") and not speed.enabled("written") and speed.enabled("lean")
    monkeypatch.setenv(speed.SWITCH, "all")
    assert not any(speed.enabled(name) for name in speed.NAMES)
    monkeypatch.delenv(speed.SWITCH)
    assert all(speed.enabled(name) for name in speed.NAMES)


@pytest.mark.parametrize(
    ("experiment", "flat", "torchs"),
    [("ddqn-initial", ChunkedRMSprop, th.optim.RMSprop), ("ppo-zoo", FlatAdam, th.optim.Adam)],
)
def test_flat_off_builds_torchs_optimizers(experiment, flat, torchs, monkeypatch: pytest.MonkeyPatch) -> None:
    assert type(build(experiment).policy.optimizer) is flat
    monkeypatch.setenv(speed.SWITCH, "flat")
    assert type(build(experiment).policy.optimizer) is torchs


def test_lean_off_takes_the_modules_forward(monkeypatch: pytest.MonkeyPatch) -> None:
    model = build("ddqn-initial")
    assert dense_layers(model.q_net) is not None
    monkeypatch.setenv(speed.SWITCH, "lean")
    assert dense_layers(model.q_net) is None
    assert model.replay_buffer is not None  # built before the switch: its class stays
    assert type(build("ddqn-initial").replay_buffer).__name__ == "ReplayBuffer"


def train(tmp_path: Path, experiment: str, off: str, *overrides: str) -> Path:
    run_dir = tmp_path / (off or "default")
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", speed.SWITCH: off}
    sets = [arg for override in overrides for arg in ("--set", override)]
    command = [sys.executable, "-m", "harness.train", experiment, "--seed", "3", "--run-dir", str(run_dir)]
    done = subprocess.run(
        [*command, "--no-progress", "--threads", "1", *sets],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return run_dir


@pytest.mark.slow
@pytest.mark.parametrize(
    ("experiment", "overrides"),
    [
        ("ddqn-initial", ("budget.episodes=30", "test.episodes=5")),
        ("dqn-zoo", ("budget.timesteps=3000", "algo.learning_starts=500", "test.episodes=5")),
        ("ppo", ("budget.timesteps=4000", "test.episodes=5")),
    ],
)
def test_every_technique_off_learns_the_same_episodes(tmp_path, experiment, overrides) -> None:
    """Native kernel, flat optimizers, written-out gradients, lean forwards, the kept heap: all off,
    the row's episodes.csv and test scores are the default run's, column for column."""
    lines = compare(
        train(tmp_path, experiment, "", *overrides), train(tmp_path, experiment, "all", *overrides)
    )
    assert not [line for line in lines if line.startswith("DIFF")], lines


@pytest.mark.slow
def test_flat_off_runs_torchs_rmsprop_without_chunked_rmsprops_own_option(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """cnn-dqn's ``fuse_large`` is ChunkedRMSprop's; with ``flat`` off torch's RMSprop runs without it."""
    monkeypatch.setenv(speed.SWITCH, "flat")
    optimizer = build("cnn-dqn").policy.optimizer
    assert type(optimizer) is th.optim.RMSprop
    assert optimizer.defaults["alpha"] == 0.95 and "fuse_large" not in optimizer.defaults
