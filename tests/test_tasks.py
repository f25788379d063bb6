"""Tasks beyond CartPole: any discrete-action gymnasium env, the rows on Acrobot-v1 and LunarLander-v3,
VecNormalize's statistics as plain data, the matrix per task and the report's section per task."""

from __future__ import annotations

import contextlib
import io
import json
import shutil

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from harness.config.experiment import load_experiment
from harness.core.errors import HarnessError
from harness.core.tasks import TASKS, check_task, task
from harness.envs.episodes import held_out_seeds, run_episodes
from harness.envs.make import make_vec_env
from harness.envs.normalize import FILENAME, ObservationStats
from harness.execution.reproduce import ReproduceSettings, matrix
from harness.experiments.__main__ import main as list_main
from harness.reporting.report import report
from harness.runfolder.status import read_status
from harness.runfolder.table import table
from harness.training.build import build_model
from harness.training.evaluate import evaluate
from harness.training.train import train
from harness.tuning.study import studies_dir
from harness.tuning.tune import TuneSettings, run_study
from tests.test_figures import write_run

ROWS = ("dqn-zoo", "qrdqn-zoo", "ppo-zoo", "dqn-v2", "ddqn-v2", "dueling-v2", "ppo")


def test_a_task_is_its_spec_threshold_and_cartpole_scores_by_length():
    assert [task(env_id).threshold for env_id in TASKS.values()] == [475.0, -100.0, 200.0]
    assert task("CartPole-v1").paper and not task("Acrobot-v1").paper
    assert task("LunarLander-v3").short == "lunarlander" and task("MountainCar-v0").short == "MountainCar-v0"
    assert task("Acrobot-v1").solved(-100.0) and not task("Acrobot-v1").solved(-100.5)


def test_the_experiments_list_rows_on_acrobot_and_lunarlander():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert list_main([]) == 0
    lines = {line.split()[0]: line.split()[1] for line in out.getvalue().splitlines()}
    for short, env_id in (("acrobot", "Acrobot-v1"), ("lunarlander", "LunarLander-v3")):
        assert {lines[f"{row}-{short}"] for row in ROWS} == {env_id}


def test_the_paper_rows_keep_the_v2_settings_and_change_only_the_budget():
    for short in ("acrobot", "lunarlander"):
        for row, source in (("dqn-v2", "dqn-v2"), ("ddqn-v2", "ddqn-v2"), ("ppo", "ppo")):
            ours, paper = load_experiment(f"{row}-{short}"), load_experiment(source)
            assert ours.algo == paper.algo and ours.policy == paper.policy and ours.method == paper.method
            assert ours.env.terminal_reward is None and ours.budget.timesteps == 100000
        dueling, ddqn = load_experiment(f"dueling-v2-{short}"), load_experiment(f"ddqn-v2-{short}")
        assert dueling.algo == ddqn.algo and dueling.method == "dueling-ddqn"
        assert {**dueling.policy, "dueling": False} == ddqn.policy and dueling.policy["dueling"]


def test_reproduce_task_runs_that_task_and_the_default_stays_cartpole(tmp_path):
    def rows(**settings) -> set[str]:
        return {job.experiment for job in matrix(ReproduceSettings(seeds=1, runs_dir=tmp_path, **settings))}

    acrobot, default, every = rows(task="acrobot"), rows(), rows(task="all")
    assert acrobot == {f"{row}-acrobot" for row in ROWS}
    assert all(load_experiment(name).env.id == "CartPole-v1" for name in default) and "dqn-v2" in default
    assert every == default | acrobot | rows(task="lunarlander")
    with pytest.raises(HarnessError, match="--task must be one of cartpole, acrobot, lunarlander or all"):
        ReproduceSettings(task="pong")


def test_observation_stats_normalise_as_vecnormalize_does_and_survive_json(tmp_path):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Acrobot-v1")]))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)  # the running statistics move
    venv.training = False
    stats = ObservationStats.of(model)
    assert stats is not None and not np.allclose(stats.mean, 0.0)
    observations = np.random.default_rng(0).normal(size=(7, 6)).astype(np.float32) * 3
    assert np.array_equal(stats(observations), venv.normalize_obs(observations))
    (tmp_path / FILENAME).write_text(stats.to_json())
    again = ObservationStats.read(tmp_path)
    assert again is not None and np.array_equal(again(observations), stats(observations))
    (tmp_path / FILENAME).write_text('{"mean": [1]}')
    with pytest.raises(HarnessError, match="not VecNormalize statistics this harness wrote"):
        ObservationStats.read(tmp_path)
    assert ObservationStats.read(tmp_path / "elsewhere") is None


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("dqn-zoo-acrobot", []),
        ("ppo-zoo-acrobot", ["env.n_envs=2"]),  # 16 envs x 256 steps would end no episode in 2,000
        ("dqn-zoo-lunarlander", []),
        ("ppo-lunarlander", []),
    ],
)
def test_a_2000_step_run_writes_a_complete_run_folder(tmp_path, name, overrides):
    config = load_experiment(name, ["budget.timesteps=2000", "test.episodes=3", *overrides])
    run_dir = train(config, 0, tmp_path / name / "seed-0", progress_bar=False)
    result = evaluate(run_dir)
    assert read_status(run_dir) == "done"
    assert {"config.yaml", "episodes.csv", "model.zip", "status", "test.json"} <= {
        p.name for p in run_dir.iterdir()
    }
    assert (run_dir / FILENAME).is_file() == config.env.normalize
    episodes = pd.read_csv(run_dir / "episodes.csv")
    assert len(episodes) >= 1 and episodes["timesteps"].iloc[-1] <= 2048
    assert (episodes["score"] == episodes["reward"]).all()  # off CartPole the score is the return
    assert len(result["scores"]) == 3 and result["mean"] == pytest.approx(np.mean(result["scores"]))
    row = table(tmp_path).iloc[0]
    assert row["task"] == config.env.id and row["solved"] == (result["mean"] >= task(config.env.id).threshold)


@pytest.mark.slow
def test_learning_happens_on_acrobot(tmp_path):
    """The paper's PPO on Acrobot-v1 for 10,000 steps: its last training episodes and its greedy test
    return well above its first (stochastic, untrained) episodes, which mostly time out at -500."""
    config = load_experiment("ppo-acrobot", ["budget.timesteps=10000", "test.episodes=10"])
    run_dir = train(config, 0, tmp_path / "ppo-acrobot", progress_bar=False)
    returns = pd.read_csv(run_dir / "episodes.csv")["score"]
    first = returns.iloc[:5].mean()
    assert returns.iloc[-10:].mean() > first + 150, returns.tolist()
    assert evaluate(run_dir)["mean"] > first + 150


@pytest.mark.slow
def test_learning_happens_on_lunarlander(tmp_path):
    """rl-zoo3's DQN on LunarLander-v3 for 8,000 steps: its greedy test return beats the same seed's
    untrained network's on the same ten held-out episodes by 150."""
    config = load_experiment("dqn-zoo-lunarlander", ["budget.timesteps=8000", "test.episodes=10"])
    seeds = held_out_seeds(10)
    before = float(np.mean(run_episodes(build_model(config, make_vec_env(config, 0), 0), config, seeds)))
    after = evaluate(train(config, 0, tmp_path / "dqn-zoo-lunarlander", progress_bar=False))["mean"]
    assert after > before + 150, (before, after)


def test_the_report_has_a_section_per_task_with_the_paper_question(tmp_path):
    runs = tmp_path / "runs"
    for seed in range(3):
        write_run(
            runs, "dqn-v2", seed, {"method": "dqn", "group": "paper", "paper_score": 137.41}, 300.0, [9, 30]
        )
    rows = {
        "dqn-v2-acrobot": ("dqn", -300.0),
        "ddqn-v2-acrobot": ("ddqn", -90.0),
        "dqn-zoo-acrobot": ("sb3-dqn", -80.0),
    }
    for name, (method, mean) in rows.items():
        zoo = {"benchmark": "rl-zoo3 benchmark.md, dqn Acrobot-v1: -76.639 +- 11.752"}
        config = {"method": method, "group": "zoo" if "zoo" in name else "paper", "env": {"id": "Acrobot-v1"}}
        for seed in range(3):
            write_run(runs, name, seed, {**config, "provenance": zoo}, mean - seed * 10.0, [-500, -200])
    summary = report(runs, tmp_path / "results")
    by_name = summary.set_index("experiment")
    assert list(summary["task"]) == ["CartPole-v1", "Acrobot-v1", "Acrobot-v1", "Acrobot-v1"]
    assert by_name.loc["ddqn-v2-acrobot", "solved"] == 2 and by_name.loc["dqn-v2", "solved"] == 0
    assert pd.isna(by_name.loc["dqn-v2-acrobot", "frac_500"]) and by_name.loc["dqn-v2", "frac_500"] == 0.0
    text = (tmp_path / "results" / "RESULTS.md").read_text()
    section = text[text.index("## Acrobot-v1") :]
    assert "| ddqn-v2-acrobot > dqn-v2-acrobot | 1.00 [1.00, 1.00] |" in section
    assert "1. ddqn-v2-acrobot (ddqn): -100.0" in section
    assert "| dqn-zoo-acrobot | zoo | -90.0" in section and "| -76.6 ± 11.8 | 1/3 |" in section
    curves = pd.read_csv(tmp_path / "results" / "figures" / "acrobot" / "score.csv")
    assert curves["mean"].min() == -500.0  # returns, not clipped to CartPole's [0, 500]
    assert json.loads((runs / "dqn-v2" / "seed-0" / "test.json").read_text())["mean"] == 300.0
    shutil.rmtree(runs / "dqn-v2")  # a runs folder of another task alone: no CartPole section
    only = report(runs, tmp_path / "acrobot-only")
    assert set(only["task"]) == {"Acrobot-v1"}
    text = (tmp_path / "acrobot-only" / "RESULTS.md").read_text()
    assert "## Acrobot-v1" in text and "CartPole" not in text


@pytest.mark.slow
def test_a_study_tunes_on_acrobot_and_validates_against_its_threshold(tmp_path, monkeypatch):
    """``harness.tune ddqn --task acrobot``'s pipeline on a shrunk copy of studies/acrobot/ddqn.yaml:
    trials on Acrobot-v1, the study named ddqn-acrobot, validation counting seeds at -100."""
    monkeypatch.chdir(tmp_path)
    text = (studies_dir("acrobot") / "ddqn.yaml").read_text()
    for old, new in (
        ("timesteps: 30000", "timesteps: 600"),
        ("eval_every: 3000", "eval_every: 300"),
        ("eval_episodes: 5", "eval_episodes: 1"),
        ("seeds: 3", "seeds: 1"),
        ("final_episodes: 50", "final_episodes: 2"),
        ("test: {batch: 10}", "test: {batch: 10, episodes: 3}"),
    ):
        assert old in text
        text = text.replace(old, new)
    (tmp_path / "ddqn.yaml").write_text(text)
    outcome = run_study(TuneSettings("ddqn.yaml", trials=1, progress=False, validate=1, task="acrobot"))
    assert outcome.finished == 1 and outcome.validated is not None
    folder = tmp_path / "runs" / "studies" / "ddqn-acrobot"
    assert "seeds >= -100 |" in (folder / "validation.md").read_text()
    assert load_experiment(str(folder / "best.yaml")).env.id == "Acrobot-v1"
    assert outcome.validated["solved"] == sum(score >= -100 for score in outcome.validated["scores"])


def _needs_box2d(**_: object) -> gym.Env:
    raise gym.error.DependencyNotInstalled('Box2D is not installed, run `pip install "gymnasium[box2d]"`')


def test_a_task_whose_package_is_missing_is_one_line_naming_it():
    gym.register("HarnessNeedsBox2D-v0", entry_point=_needs_box2d)
    try:
        with pytest.raises(HarnessError, match=r"^exp.yaml: env.id HarnessNeedsBox2D-v0 needs box2d \(pip"):
            check_task("HarnessNeedsBox2D-v0", "exp.yaml")
    finally:
        gym.registry.pop("HarnessNeedsBox2D-v0")
