"""Stop rules during training (harness.training.budget): the evaluation stop's consecutive passes and
confirmation, and keep_best's model."""

from __future__ import annotations

import csv

import pytest

from harness.config.experiment import load_experiment
from harness.core.errors import HarnessError
from harness.envs.episodes import (
    EVAL_SEED_BASE,
    held_out_seeds,
    run_episodes,
)


def test_eval_stop_needs_consecutive_passing_evaluations():
    from harness.training.budget import StopOnEvalScore

    config = load_experiment(
        "dqn-zoo", ["budget.eval_stop={every: 1000, episodes: 10, score: 500, consecutive: 3}"]
    )
    stop = config.budget.eval_stop
    assert stop is not None and stop.consecutive == 3
    rule = StopOnEvalScore(config, stop.every, stop.episodes, stop.score, stop.consecutive)
    assert rule.on_result is not None
    means = [500.0, 480.0, 500.0, 500.0, 500.0]  # one lucky 500, a miss, then three in a row
    keep = [
        rule.on_result({"timesteps": 1000.0 * i, "wall_s": 0.0, "mean": m}, None) for i, m in enumerate(means)
    ]
    assert keep == [True, True, True, True, False]
    assert (
        load_experiment(
            "dqn-zoo", ["budget.eval_stop={every: 1000, episodes: 10, score: 500}"]
        ).budget.eval_stop.consecutive
        == 1
    )
    for bad in ("consecutive: 0", "consecutive: 1.5", "patience: 2"):
        with pytest.raises(HarnessError, match="budget.eval_stop must be"):
            load_experiment("dqn-zoo", [f"budget.eval_stop={{every: 1000, episodes: 10, score: 500, {bad}}}"])


@pytest.mark.slow
def test_keep_best_leaves_the_model_of_the_best_evaluation_when_the_stop_never_fires(tmp_path):
    from harness.training.safe_load import load_model
    from harness.training.train import train

    def trained(keep_best: str, confirm: str = "") -> tuple[list[dict[str, str]], float]:
        config = load_experiment(
            "ddqn-initial",
            [
                "policy.net_arch=[32, 32]",
                "test.episodes=5",
                "budget.episodes=null",
                "budget.timesteps=3000",
                "budget.stop_score=null",
                f"budget.eval_stop={{every: 250, episodes: 2, score: 500, keep_best: {keep_best}{confirm}}}",
            ],
        )
        run_dir = train(config, 0, tmp_path / f"{keep_best}{len(confirm)}", progress_bar=False)
        with open(run_dir / "evaluations.csv", newline="") as handle:
            evaluations = list(csv.DictReader(handle))
        model = load_model(config, run_dir / "model.zip")  # what the test and the user get
        again = run_episodes(model, config, held_out_seeds(5 if confirm else 2, EVAL_SEED_BASE))
        return evaluations, sum(again) / len(again)

    evaluations, kept_mean = trained("true")
    means = [float(row["mean"]) for row in evaluations]
    kept = [row for row in evaluations if row["kept"] == "1"]
    assert len(evaluations) == 12 and len(kept) == 1
    assert float(kept[0]["mean"]) == max(means) > means[-1]  # this run drifted down after its best
    assert kept_mean == max(means)  # model.zip holds the best evaluation's parameters
    evaluations, last_mean = trained("false")
    assert [float(row["mean"]) for row in evaluations] == means  # keeping costs the training nothing
    assert last_mean == means[-1] and evaluations[-1]["kept"] == "1"

    # confirm: a would-be best plays 3 more episodes, and the kept one is the best over all 5
    evaluations, kept_mean = trained("true", ", confirm: 3")
    assert [float(row["mean"]) for row in evaluations] == means  # confirming costs the training nothing
    confirmed = [row for row in evaluations if row["confirmed"]]
    assert confirmed[0] is evaluations[0] and len(confirmed) < len(evaluations)
    for index, row in enumerate(evaluations):  # confirmed exactly where the 2-episode mean reached the best
        before = [float(r["confirmed"]) for r in evaluations[:index] if r["confirmed"]]
        assert bool(row["confirmed"]) == (not before or float(row["mean"]) >= max(before))
    kept = [row for row in evaluations if row["kept"] == "1"]
    assert len(kept) == 1 and float(kept[0]["confirmed"]) == max(float(r["confirmed"]) for r in confirmed)
    assert kept_mean == pytest.approx(float(kept[0]["confirmed"]), abs=0.005)  # all 5 episodes, replayed
    for bad in ("keep_best: 1", "confirm: 3", "keep_best: true, confirm: 0", "keep_best: true, confirm: 1.5"):
        with pytest.raises(HarnessError, match="budget.eval_stop must be"):
            load_experiment("dqn-zoo", [f"budget.eval_stop={{every: 1000, episodes: 10, score: 500, {bad}}}"])
