"""Tuning for robust configurations: multi-seed trials, their aggregate and pruning, the final objective,
the wall-time constraint, and the validation stage (harness.tuning.validation)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from harness.config.experiment import load_experiment
from harness.core.yamlio import read_mapping
from harness.envs.episodes import (
    EVAL_SEED_BASE,
    SELECTION_SEED_BASE,
    TEST_SEED_BASE,
    held_out_seeds,
    run_episodes,
)
from harness.runfolder.data import read_test
from harness.tuning.objective import aggregate, run_trial, trial_seeds
from harness.tuning.study import load_study
from harness.tuning.tune import TuneSettings, run_study
from harness.tuning.validation import VALIDATION_SEEDS, Candidate, choose

DATA = Path(__file__).parent / "data"


TINY = str(DATA / "tiny-study.yaml")


ROOT = Path(__file__).resolve().parent.parent


SMALL = {
    "algo.learning_rate": 1e-3,
    "algo.learning_starts": 100,
    "policy.net_arch": "16",
    "optimizer": "adam",
}


def one_small_trial(study_def, folder: Path, seeds: list[int]) -> optuna.Study:
    """A study (no pruning) that has run one trial of a small, quick configuration on ``seeds``."""
    study = optuna.create_study(direction="maximize", pruner=optuna.pruners.NopPruner())
    study.enqueue_trial(SMALL)
    study.optimize(lambda trial: run_trial(study_def, trial, folder, seeds), n_trials=1)
    return study


def test_seed_aggregates_on_hand_computed_values():
    values = [500.0, 400.0, 300.0]
    assert aggregate(values, "worst") == 300.0
    assert aggregate(values, "mean") == 400.0
    # population std: sqrt((100^2 + 0 + 100^2) / 3) = 81.6497
    assert aggregate(values, "mean_minus_std") == pytest.approx(400.0 - 81.6497, abs=1e-3)
    assert aggregate([250.0], "mean_minus_std") == 250.0 and aggregate([], "worst") == 0.0


def test_validation_picks_the_robust_configuration_over_the_lucky_one():
    lucky = Candidate(trial=3, value=500.0, scores=(500.0, 500.0, 500.0, 500.0, 120.0))  # mean 424
    robust = Candidate(trial=7, value=455.0, scores=(490.0, 481.5, 500.0, 478.0, 495.0))  # mean 488.9
    steady_but_low = Candidate(trial=9, value=470.0, scores=(440.0, 441.0, 442.0, 443.0, 444.0))
    assert choose([lucky, robust, steady_but_low]) is robust
    assert robust.worst == 478.0 and robust.solved == 5 and lucky.solved == 4


def test_among_configurations_that_tie_at_500_the_faster_one_is_chosen():
    perfect = (500.0,) * 5
    slow = Candidate(trial=2, value=480.0, scores=perfect, walls=(30.0, 31.0, 29.0, 80.0, 30.5))
    fast = Candidate(trial=5, value=400.0, scores=perfect, walls=(12.0, 40.0, 11.0, 13.0, 12.5))
    unknown = Candidate(trial=6, value=499.0, scores=perfect)  # no wall times: never preferred
    assert fast.wall == 12.5 and slow.wall == 30.5 and unknown.wall == float("inf")
    assert choose([slow, unknown, fast]) is fast
    # the wall time only breaks ties: a faster configuration with a worse seed loses
    shaky = Candidate(trial=8, value=500.0, scores=(500.0, 500.0, 500.0, 500.0, 470.0), walls=(1.0,) * 5)
    assert choose([shaky, slow]) is slow


def test_trial_validation_reproduce_and_test_seeds_are_disjoint():
    trial, validation = set(trial_seeds(10)), set(VALIDATION_SEEDS)
    reproduce = set(range(100))  # make reproduce trains seeds 0 .. --seeds - 1
    test_episodes = set(held_out_seeds(100))  # the test episodes' reset seeds
    assert not trial & validation and not (trial | validation) & reproduce
    assert min(test_episodes) == TEST_SEED_BASE and not (trial | validation | reproduce) & test_episodes


def test_a_multi_seed_trial_reports_over_every_seed_and_keeps_each_value(tmp_path):
    study_def = load_study(TINY)
    seeds = trial_seeds(2)
    study = one_small_trial(study_def, tmp_path, seeds)
    trial = study.trials[0]
    assert trial.state == TrialState.COMPLETE
    values = trial.user_attrs["seed_values"]
    assert trial.user_attrs["seeds"] == seeds and len(values) == 2
    assert trial.value == pytest.approx(min(values), abs=1e-3)  # the default aggregate: the worst seed
    # reports cover both seeds' schedules: steps 1..n_evals for the first, n_evals+1..2*n_evals next
    assert sorted(trial.intermediate_values) == list(range(1, 2 * study_def.n_evals + 1))
    for seed in seeds:
        assert read_mapping(tmp_path / f"trial-0/seed-{seed}/config.yaml")["seed"] == seed


def test_within_a_wall_limit_the_validation_chooses_the_robust_configuration_that_fits():
    perfect = (500.0,) * 5
    slow = Candidate(trial=2, value=500.0, scores=perfect, walls=(90.0,) * 5)
    fits = Candidate(trial=4, value=480.0, scores=(500.0, 500.0, 490.0, 500.0, 500.0), walls=(30.0,) * 5)
    shaky = Candidate(trial=6, value=490.0, scores=(500.0, 500.0, 300.0, 500.0, 500.0), walls=(10.0,) * 5)
    assert choose([slow, fits, shaky]) is slow  # no limit: the best worst seed
    assert choose([slow, fits, shaky], wall_limit=35.0) is fits
    assert choose([slow], wall_limit=35.0) is slow  # none fits: the robust one all the same
    # none passes both halves of the bar: the robust choice, whatever the wall
    assert choose([slow, shaky], wall_limit=35.0) is slow


def test_a_wall_limit_makes_slow_trials_infeasible_and_puts_feasible_ones_first(tmp_path):
    """trial.wall_limit: the constraint is the seeds' median training wall (episodes.csv) less the
    limit; top_trials validates feasible trials before infeasible ones of higher value."""
    from dataclasses import replace

    from harness.runfolder.data import training_seconds
    from harness.tuning.validation import feasible, top_trials

    study_def = replace(load_study(TINY), wall_limit=1000.0)
    seeds = trial_seeds(3)
    study = one_small_trial(study_def, tmp_path, seeds)
    trial = study.trials[0]
    walls = [training_seconds(tmp_path / f"trial-0/seed-{seed}") for seed in seeds]
    assert trial.user_attrs["seed_walls"] == pytest.approx(walls, abs=0.01)
    assert trial.constraints["wall"] == pytest.approx(sorted(walls)[1] - 1000.0, abs=0.01) and feasible(trial)
    slow = optuna.trial.create_trial(value=500.0, params={}, distributions={})
    study.add_trial(slow)
    study.add_trial(optuna.trial.create_trial(value=1.0, params={}, distributions={}))  # below any episode
    # an infeasible trial of the highest value goes after the feasible ones
    infeasible = study.ask()
    infeasible.set_constraint("wall", 5.0)
    study.tell(infeasible, 600.0)
    order = [t.number for t in top_trials(study, 4)]
    assert order == [1, 0, 2, 3] and not feasible(study.trials[3])
    assert study.best_trial.number == 1  # Optuna's best skips the infeasible trial too


def test_the_final_objective_scores_the_policy_a_run_ends_with_on_the_selection_seeds(tmp_path):
    """objective: final: each seed's value is its saved model's mean over final_episodes greedy
    episodes on seeds disjoint from the periodic evaluations' and the test's."""
    from dataclasses import replace

    from harness.training.safe_load import load_model
    from harness.tuning.study import build_config

    study_def = replace(load_study(TINY), objective="final", final_episodes=4)
    seeds = trial_seeds(2)
    study = one_small_trial(study_def, tmp_path, seeds)
    trial = study.trials[0]
    assert trial.state == TrialState.COMPLETE
    config = build_config(study_def, trial.params)
    selection = held_out_seeds(4, SELECTION_SEED_BASE)
    rescored = []
    for seed in seeds:
        model = load_model(config, tmp_path / f"trial-0/seed-{seed}/model.zip")
        scores = run_episodes(model, config, selection)
        rescored.append(sum(scores) / len(scores))
    assert trial.user_attrs["seed_values"] == pytest.approx(rescored, abs=1e-3)
    assert trial.value == pytest.approx(min(rescored), abs=1e-3)
    assert (
        not set(selection) & set(held_out_seeds(1000, EVAL_SEED_BASE))
        and min(selection) > TEST_SEED_BASE + 10**5
    )


@pytest.mark.slow
def test_validation_stage_trains_the_top_trials_on_fresh_seeds_and_writes_best_yaml(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    outcome = run_study(
        TuneSettings(TINY, trials=2, seeds_per_trial=1, validate=1, progress=False, pruner="none")
    )
    assert outcome.failures == [] and outcome.validated is not None
    out = tmp_path / "runs" / "studies" / "tiny-study"
    study = optuna.load_study(
        study_name="tiny-study",
        storage=optuna.storages.JournalStorage(
            optuna.storages.journal.JournalFileBackend(str(out / "journal.log"))
        ),
    )
    top = max(study.get_trials(states=(TrialState.COMPLETE,)), key=lambda t: t.value)
    runs = [out / "validation" / f"trial-{top.number}" / f"seed-{seed}" for seed in VALIDATION_SEEDS]
    scores = [read_test(run / "test.json")["mean"] for run in runs]
    assert all(len(read_test(run / "test.json")["scores"]) == 100 for run in runs)  # the full test
    assert [read_mapping(run / "config.yaml")["seed"] for run in runs] == list(VALIDATION_SEEDS)
    best = load_experiment(str(out / "best.yaml"))
    assert best.provenance is not None and best.provenance["trial"] == top.number
    assert best.provenance["validation"]["test_means"] == scores
    assert best.provenance["validation"]["worst"] == min(scores)
    rows = (out / "validation.csv").read_text().strip().splitlines()
    assert len(rows) == 2 and rows[1].startswith(f"{top.number},")
    assert "(chosen)" in (out / "validation.md").read_text()
    assert "&id" not in (out / "best.yaml").read_text()  # the optimizer bundle written out, not aliased


@pytest.mark.slow
def test_validation_resumes_after_a_kill(tmp_path):
    """Kill the study's process during validation; the same command keeps the finished runs."""
    command = [
        sys.executable,
        "-m",
        "harness.tune",
        TINY,
        "--trials",
        "1",
        "--validate",
        "1",
        "--no-progress",
    ]
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONPATH": str(ROOT)}
    first = subprocess.Popen(command, cwd=tmp_path, env=env, start_new_session=True)
    folder = tmp_path / "runs" / "studies" / "tiny-study" / "validation"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not list(folder.glob("trial-*/seed-*/test.json")):
        time.sleep(0.2)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    done = sorted(folder.glob("trial-*/seed-*/test.json"))
    assert 1 <= len(done) < len(VALIDATION_SEEDS), "killed in the middle of the validation runs"
    kept = {path: path.stat().st_mtime_ns for path in done}
    second = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert second.returncode == 0, second.stderr[-2000:]
    assert all(path.stat().st_mtime_ns == mtime for path, mtime in kept.items())  # not retrained
    assert len(list(folder.glob("trial-*/seed-*/test.json"))) == len(VALIDATION_SEEDS)
    assert "validated: trial 0" in second.stdout
    lines = second.stdout.strip().splitlines()
    table = lines[lines.index(next(line for line in lines if line.startswith("validated: trial 0"))) + 2 :][
        :5
    ]
    assert [int(line.split()[0]) for line in table] == list(VALIDATION_SEEDS)  # a row per seed
    assert all(float(line.split()[1]) >= 0 and float(line.split()[2]) > 0 for line in table)  # score, wall
    assert re.fullmatch(r"wall \d+ s", lines[-1])  # the total, last


def test_enqueued_trials_are_validated_whatever_their_value():
    from harness.tuning.validation import top_trials

    study = optuna.create_study(direction="maximize")
    distribution = {"x": optuna.distributions.FloatDistribution(0.0, 1.0)}
    study.enqueue_trial({"x": 0.1})  # an earlier study's pick: a low value here
    for value in (10.0, 300.0, 200.0, 250.0):  # trial 0 is the enqueued one
        study.tell(study.ask(distribution), value)
    assert study.trials[0].params == {"x": 0.1}
    assert [t.number for t in top_trials(study, 2)] == [1, 3, 0]  # the top two, then the enqueued one
    assert [t.number for t in top_trials(study, 4)] == [1, 3, 2, 0]  # already among the top: once
