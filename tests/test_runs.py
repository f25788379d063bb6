"""The train and evaluate commands end to end: run folder, budgets, stop rule, determinism, learning."""

from __future__ import annotations

import csv
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from harness.config.experiment import load_experiment
from harness.core.errors import HarnessError
from harness.runfolder.status import read_status
from harness.training.callbacks import EPISODE_COLUMNS
from harness.training.evaluate import evaluate
from harness.training.train import train

FAST = ("policy.net_arch=[32, 32]", "test.episodes=5")


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    return subprocess.run(
        [sys.executable, "-m", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=300
    )


def test_episode_budget_gives_exactly_that_many_episodes(tmp_path):
    config = load_experiment("dqn-initial", [*FAST, "budget.episodes=100", "algo.learning_starts=100000"])
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    episodes = rows(run_dir / "episodes.csv")
    assert [int(r["episode"]) for r in episodes] == list(range(1, 101))
    assert list(episodes[0]) == list(EPISODE_COLUMNS)
    assert all(r["loss"] == "" and r["accuracy"] == "" for r in episodes)  # no gradient step: left empty
    assert sum(int(r["score"]) for r in episodes) == int(episodes[-1]["timesteps"])
    assert all(float(r["reward"]) == int(r["score"]) - 101 for r in episodes if int(r["score"]) < 500)


def test_stop_rule_stops_at_the_first_episode_reaching_the_score(tmp_path):
    config = load_experiment("dqn-initial", [*FAST, "budget.stop_score=40", "algo.learning_starts=100000"])
    episodes = rows(train(config, 0, tmp_path / "run", progress_bar=False) / "episodes.csv")
    scores = [int(r["score"]) for r in episodes]
    assert scores[-1] >= 40 and all(score < 40 for score in scores[:-1])
    assert len(scores) < 100


def test_same_seed_same_scores(tmp_path):
    overrides = [*FAST, "budget.episodes=30", "algo.learning_starts=200"]
    first = train(load_experiment("ddqn-initial", overrides), 3, tmp_path / "a", progress_bar=False)
    second = train(load_experiment("ddqn-initial", overrides), 3, tmp_path / "b", progress_bar=False)
    scores = [[r["score"] for r in rows(d / "episodes.csv")] for d in (first, second)]
    losses = [[r["loss"] for r in rows(d / "episodes.csv")] for d in (first, second)]
    assert scores[0] == scores[1] and losses[0] == losses[1]
    assert any(loss for loss in losses[0])
    assert evaluate(first)["scores"] == evaluate(second)["scores"]


@pytest.mark.slow
def test_ddqn_v2_learns_on_a_short_budget(tmp_path):
    """Random play scores about 22; 80 episodes of the paper's best DDQN score far more."""
    config = load_experiment("ddqn-v2", ["budget.episodes=80", "test.episodes=20"])
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    result = evaluate(run_dir)
    assert result["mean"] > 60, result
    episodes = rows(run_dir / "episodes.csv")
    accuracy = [float(r["accuracy"]) for r in episodes if r["accuracy"]]
    assert 0.5 < sum(accuracy[-20:]) / 20 <= 1.0


@pytest.mark.slow
def test_cli_writes_the_run_folder_and_test_json(tmp_path):
    run_dir = tmp_path / "cli-run"
    result = cli(
        "harness.train",
        "dqn-initial",
        "--seed",
        "1",
        "--run-dir",
        str(run_dir),
        "--no-progress",
        *(f"--set={item}" for item in [*FAST, "budget.episodes=12"]),
    )
    assert result.returncode == 0, result.stderr
    assert "test:" in result.stdout
    for name in ("config.yaml", "episodes.csv", "model.zip", "status", "test.json"):
        assert (run_dir / name).is_file(), name
    assert list(run_dir.glob("events.out.tfevents.*"))
    assert read_status(run_dir) == "done"
    test = json.loads((run_dir / "test.json").read_text())
    assert set(test) >= {"mean", "std", "min", "max", "scores", "episodes", "seeds"}
    assert len(test["scores"]) == test["episodes"] == 5
    assert min(test["seeds"]) >= 1_000_000  # disjoint from training seeds
    assert "budget:\n  episodes: 12" in (run_dir / "config.yaml").read_text()

    video = cli("harness.evaluate", str(run_dir), "--episodes", "2", "--video")
    assert video.returncode == 0, video.stderr
    assert list((run_dir / "videos").glob("*.mp4"))


def test_tensorboard_has_the_paper_tags(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = load_experiment("ddqn-initial", [*FAST, "budget.episodes=40", "algo.learning_starts=200"])
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    events = EventAccumulator(str(run_dir)).Reload()
    tags = set(events.Tags()["scalars"])
    assert {f"paper/{t}" for t in ("score", "reward", "loss", "accuracy", "q_value", "epsilon")} <= tags
    assert {f"paper_steps/{t}" for t in ("score", "reward", "loss", "accuracy", "q_value")} <= tags
    assert "train/loss" in tags and "rollout/exploration_rate" in tags
    episodes = rows(run_dir / "episodes.csv")
    by_step = events.Scalars("paper_steps/score")
    assert [e.step for e in by_step] == [int(r["timesteps"]) for r in episodes]  # env steps, as rollout/*
    assert [e.value for e in by_step] == [float(r["score"]) for r in episodes]
    from tensorboard.plugins.custom_scalar import layout_pb2

    layout = layout_pb2.Layout()
    layout.ParseFromString(events.Tensors("custom_scalars__config__")[0].tensor_proto.string_val[0])
    charts = {c.title: list(c.multiline.tag) for cat in layout.category for c in cat.chart}
    assert [cat.title for cat in layout.category] == ["paper, per episode", "paper, per env step"]
    assert set(charts) == {"score", "reward", "loss", "accuracy", "q_value"}
    assert charts["score"] == ["paper_steps/score", "rollout/ep_len_mean"]


def dead_pid() -> int:
    """The pid of a process that has exited (and been reaped)."""
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def test_live_run_is_refused_and_killed_run_is_restarted_and_finished_run_is_kept(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (run_dir / "status").write_text(f"running\npid={live.pid} host={socket.gethostname()}\n")
        config = load_experiment("dqn-initial", [*FAST, "budget.episodes=5"])
        with pytest.raises(HarnessError, match="being trained by another live process"):
            train(config, 0, run_dir, progress_bar=False)
    finally:
        live.kill()
        live.wait()
    # The same host, a pid that is gone: the run was killed, so it is restarted.
    (run_dir / "status").write_text(f"running\npid={dead_pid()} host={socket.gethostname()}\n")
    (run_dir / "episodes.csv").write_text("stale\n")
    (run_dir / "notes.txt").write_text("mine")
    config = load_experiment("dqn-initial", [*FAST, "budget.episodes=5"])
    train(config, 0, run_dir, progress_bar=False)
    assert read_status(run_dir) == "done"
    assert rows(run_dir / "episodes.csv")[0]["episode"] == "1"
    assert (run_dir / "notes.txt").read_text() == "mine"

    before = {p.name: p.stat().st_mtime_ns for p in run_dir.iterdir()}
    again = cli("harness.train", "dqn-initial", "--run-dir", str(run_dir), "--no-progress")
    assert again.returncode == 2
    assert again.stderr.count("\n") == 1 and "--force" in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in run_dir.iterdir()} == before


@pytest.mark.parametrize(
    "args",
    [
        ("harness.train", "no-such-experiment"),
        ("harness.train", "dqn-initial", "--set", "algo.no_such_key=1"),
        ("harness.train", "dqn-initial", "--set", "algo.learning_rate=-1e-3"),
        ("harness.train", "{bad_yaml}"),
        ("harness.evaluate", "{missing}"),
        ("harness.train", "dqn-initial", "--seed", "2000000"),
        ("harness.evaluate", "{run_dir}", "--episodes", "0"),
    ],
)
def test_bad_input_gives_one_line_and_exit_2(tmp_path, args):
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("method: dqn\nalgo: [unclosed\n")
    run_dir = tmp_path / "runs" / "dqn-initial" / "seed-0"
    run_dir.mkdir(parents=True)
    (run_dir / "keep.txt").write_text("keep")
    args = [a.format(bad_yaml=bad_yaml, missing=tmp_path / "nowhere", run_dir=run_dir) for a in args]
    result = cli(*args, "--run-dir", str(run_dir)) if args[0] == "harness.train" else cli(*args)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert sorted(p.name for p in run_dir.iterdir()) == ["keep.txt"]


@pytest.mark.slow
def test_every_command_has_help():
    for module in ("harness.train", "harness.evaluate", "harness.experiments"):
        result = cli(module, "--help")
        assert result.returncode == 0 and "usage:" in result.stdout
    listing = cli("harness.experiments")
    assert "ddqn-v2" in listing.stdout and "paper: 500.0" in listing.stdout


def test_eval_stop_ends_training_at_the_first_evaluation_reaching_the_score(tmp_path):
    config = load_experiment(
        "ddqn-initial",
        [
            *FAST,
            "budget.episodes=null",
            "budget.timesteps=5000",
            "budget.stop_score=null",
            "budget.eval_stop={every: 300, episodes: 2, score: 5}",
        ],
    )
    episodes = rows(train(config, 0, tmp_path / "run", progress_bar=False) / "episodes.csv")
    assert int(episodes[-1]["timesteps"]) <= 300  # any policy scores >= 5: stopped at the first evaluation
    with pytest.raises(HarnessError, match="budget.eval_stop must be"):
        load_experiment("ddqn-initial", ["budget.eval_stop={every: 300}"])


def test_a_folder_of_the_users_files_is_refused_and_force_adds_a_run_beside_them(tmp_path):
    run_dir = tmp_path / "mine"
    run_dir.mkdir()
    (run_dir / "notes.txt").write_text("mine")
    config = load_experiment("dqn-initial", [*FAST, "budget.episodes=3"])
    with pytest.raises(HarnessError, match="holds files the harness did not write"):
        train(config, 0, run_dir, progress_bar=False)
    assert sorted(p.name for p in run_dir.iterdir()) == ["notes.txt"]
    train(config, 0, run_dir, force=True, progress_bar=False)
    assert read_status(run_dir) == "done" and (run_dir / "notes.txt").read_text() == "mine"
    train(config, 0, run_dir, force=True, progress_bar=False)  # now a run folder: --force retrains it
    assert (run_dir / "notes.txt").read_text() == "mine"
