"""PeerMedianPruner: Optuna's median rule with running peers counted (harness.tuning.pruning)."""

from __future__ import annotations

import numpy as np
import optuna
import pytest
from optuna.trial import TrialState, create_trial

from harness.core.errors import HarnessError
from harness.tuning.objective import run_trial, trial_seeds
from harness.tuning.pruning import PeerMedianPruner
from harness.tuning.study import load_study
from harness.tuning.tune import TuneSettings, make_pruner, run_study
from tests.test_tune import DATA


def _completed(study: optuna.Study, values: dict[int, float]) -> None:
    study.add_trial(create_trial(value=max(values.values()), intermediate_values=values))


def _running(study: optuna.Study, values: dict[int, float]) -> optuna.Trial:
    trial = study.ask()
    for step, value in values.items():
        trial.report(value, step)
    return trial


def _frozen(study: optuna.Study, trial: optuna.Trial) -> optuna.trial.FrozenTrial:
    return next(t for t in study.get_trials(deepcopy=False) if t.number == trial.number)


@pytest.mark.parametrize("options", [{}, {"n_warmup_steps": 2}, {"interval_steps": 3, "n_warmup_steps": 1}])
def test_without_running_peers_it_decides_as_optunas_median_pruner(options):
    """One worker never has a running peer: on studies of completed and pruned trials, with reports
    at gaps and NaN values, every decision equals MedianPruner's."""
    rng = np.random.default_rng(0)
    ours, optunas = (
        PeerMedianPruner(n_startup_trials=3, **options),
        optuna.pruners.MedianPruner(n_startup_trials=3, **options),
    )
    decisions = {True: 0, False: 0}
    for case in range(40):
        study = optuna.create_study(direction="maximize" if case % 2 else "minimize")
        for _ in range(int(rng.integers(0, 7))):
            steps = sorted(set(rng.integers(0, 8, size=int(rng.integers(1, 6))).tolist()))
            values = {int(s): float(rng.normal(200, 80)) for s in steps}
            if rng.random() < 0.3:
                study.add_trial(create_trial(state=TrialState.PRUNED, intermediate_values=values))
            else:
                _completed(study, values)
        trial = study.ask()
        for step in sorted(set(rng.integers(0, 8, size=4).tolist())):
            trial.report(float("nan") if rng.random() < 0.05 else float(rng.normal(200, 80)), int(step))
            frozen = _frozen(study, trial)
            expected = optunas.prune(study, frozen)
            assert ours.prune(study, frozen) == expected, (case, step)
            decisions[expected] += 1
    assert decisions[True] > 10 and decisions[False] > 10  # both outcomes were exercised


def test_running_trials_that_reached_the_step_count_as_peers():
    """Two workers: two trials completed, three more running at 400 when a trial reports 50 at step 3.
    MedianPruner waits for five completed trials; PeerMedianPruner sees five peers and prunes."""
    study = optuna.create_study(direction="maximize")
    for _ in range(2):
        _completed(study, {1: 380.0, 2: 390.0, 3: 400.0})
    for _ in range(3):
        _running(study, {1: 390.0, 2: 400.0, 3: 410.0})
    judged = _running(study, {1: 40.0, 2: 45.0, 3: 50.0})
    frozen = _frozen(study, judged)
    assert not optuna.pruners.MedianPruner(n_startup_trials=5).prune(study, frozen)
    assert PeerMedianPruner(n_startup_trials=5).prune(study, frozen)
    assert len(PeerMedianPruner().peers(study, frozen, 3)) == 5


def test_a_running_trial_counts_only_once_it_has_reported_at_the_step():
    study = optuna.create_study(direction="maximize")
    _completed(study, {1: 400.0, 2: 400.0})
    behind = _running(study, {1: 500.0})  # has not reached step 2 yet
    judged = _running(study, {1: 300.0, 2: 300.0})
    pruner = PeerMedianPruner(n_startup_trials=1)
    assert [t.number for t in pruner.peers(study, _frozen(study, judged), 2)] == [0]
    assert pruner.peers(study, _frozen(study, judged), 1)[-1].number == behind.number
    assert pruner.prune(study, _frozen(study, judged))  # 300 < the median at step 2 (400)


def test_the_cli_names_pick_the_pruner_with_the_study_files_options():
    assert isinstance(make_pruner("median", {"n_startup_trials": 2}), PeerMedianPruner)
    optunas = make_pruner("completed-median", {})
    assert type(optunas) is optuna.pruners.MedianPruner
    assert isinstance(make_pruner("none", {}), optuna.pruners.NopPruner)


def test_the_wilcoxon_rule_stops_a_trial_after_a_seed_whose_episodes_are_worse(tmp_path):
    """A real trial (tiny CartPole budget, scores far below 500) against a completed best trial whose
    first seed scored 500 on each of the 20 selection episodes: pruned after its first of two seeds,
    its episodes reported at steps 0-19."""
    text = (
        (DATA / "tiny-study.yaml")
        .read_text()
        .replace(
            "  eval_episodes: 2\n",
            "  eval_episodes: 2\n  objective: final\n  final_episodes: 20\n  seeds: 2\n",
        )
    )
    (tmp_path / "study.yaml").write_text(text)
    study_def = load_study(str(tmp_path / "study.yaml"))
    study = optuna.create_study(direction="maximize", pruner=make_pruner("wilcoxon", {}))
    best = {step: 500.0 for step in range(40)}
    study.add_trial(create_trial(value=500.0, intermediate_values=best, params={}, distributions={}))
    # a fixed configuration, not the sampler's draw: after 1,200 steps at the space's lowest rate it still
    # plays one action (about 10 steps an episode), far from 500
    slow = {"algo.learning_rate": 1.0e-4, "algo.learning_starts": 300, "policy.net_arch": "32-32"}
    study.enqueue_trial({**slow, "optimizer": "rmsprop"})
    trial = study.ask()
    with pytest.raises(optuna.TrialPruned, match="pruned by the Wilcoxon rule after seed 1 of 2"):
        run_trial(study_def, trial, tmp_path / "trials", trial_seeds(2), episodes=True)
    frozen = study.trials[trial.number]
    assert sorted(frozen.intermediate_values) == list(range(20))  # one seed's episodes, then the stop
    assert max(frozen.intermediate_values.values()) < 500
    assert not (tmp_path / "trials" / f"trial-{trial.number}" / f"seed-{trial_seeds(2)[1]}").exists()
    assert isinstance(make_pruner("wilcoxon", {"n_startup_trials": 5}), optuna.pruners.WilcoxonPruner)


def test_the_wilcoxon_rule_needs_the_final_objective(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(
        HarnessError, match="--pruner wilcoxon pairs final episodes; it needs trial.objective"
    ):
        run_study(TuneSettings(str(DATA / "tiny-study.yaml"), trials=1, pruner="wilcoxon", progress=False))
