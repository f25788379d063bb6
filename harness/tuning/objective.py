"""The trial objective: a configuration trained on the trial seeds with periodic evaluations, pruned.

Objective: per training seed, the mean of the periodic greedy evaluation scores (5 episodes on
evaluation seeds, disjoint from training and test seeds) at every ``eval_every`` env steps up to
the budget. Once training stops (the stop-at-500 rule), the final model's evaluation fills the
remaining slots. So 500 is the best value, reached only by a trial that scores 500 from its first
evaluation on; a trial that reaches 500 early and keeps it scores higher than one that gets there
late. A trial trains ``trial.seeds`` seeds (TRIAL_SEED_BASE + 0, 1, ...: disjoint from the seeds
``make reproduce`` trains and from the validation seeds) and combines their values by
``trial.aggregate``:

- ``worst`` (the default): the lowest seed's value. The bar a tuned row must pass is every seed
  solving CartPole, and a configuration fails it by its worst seed; the mean lets one lucky seed
  carry an unstable configuration, which is how the 1-seed studies picked rows that solved 1-2 of
  5 seeds.
- ``mean``; ``mean_minus_std`` (the mean less one population standard deviation over the seeds).

Pruning acts on every seed: at evaluation j of seed i the trial reports the aggregate of the
finished seeds' values and seed i's running mean, at step i * n_evals + j, so the median rule
compares trials at the same point of the same schedule.

``trial.objective`` says what a seed's value is:

- ``schedule`` (the default): the mean over the evaluation schedule, as above. It rewards climbing
  fast, which says little about whether the policy a run ends with solves new seeds.
- ``final``: the mean score of the policy the run ends with (the stop's, or with ``keep_best`` the
  best-evaluated one) over ``trial.final_episodes`` greedy episodes (default 50) on selection seeds
  (SELECTION_SEED_BASE + 0, 1, ...): disjoint from the periodic evaluations that chose that policy,
  so the choice is not scored on the episodes it was made on, and from the test's. This is what a
  tuned row's bar asks of each seed, on half the test's episodes.

``trial.wall_limit`` (optional, seconds) makes the tuned row's wall-time bar a constraint: a trial
whose seeds' median training wall time (evaluations during training included, as the reproduce
report counts it; ``seed_walls`` in trials.csv) exceeds it is infeasible (Optuna's
``Trial.set_constraint``). TPE then samples away from such configurations, ``best_trial`` skips
them, and the validation stage validates feasible trials first and chooses among candidates that
pass the bar (every validation seed solved, the wall within the limit) when any does.
The limit belongs to a CPU: half the zoo row's median wall in a reproduce run on it.

``trial.test`` (optional) is merged into the experiment's ``test`` section, e.g. ``{batch: 10}``:
the periodic evaluations then play their episodes side by side (harness.envs.episodes), a speed
setting that the tuned row and its best.yaml carry on.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import optuna
import torch as th

from harness.config.experiment import Experiment
from harness.config.methods import get_method
from harness.core.tasks import PAPER_TASK
from harness.envs.episodes import SELECTION_SEED_BASE, TRIAL_SEED_BASE, held_out_seeds, run_episodes
from harness.envs.normalize import ObservationStats
from harness.runfolder.data import training_seconds
from harness.training.budget import PeriodicEval
from harness.training.callbacks import state_values
from harness.training.train import train
from harness.tuning.study import AGGREGATES, StudyDef, build_config, suggest


def objective_value(results: list[dict[str, float]], n_evals: int) -> float:
    """Mean over the n_evals scheduled evaluations; slots after training stopped take the final one."""
    means = [r["mean"] for r in results][:n_evals]
    if not means:
        return 0.0
    return sum(means + [means[-1]] * (n_evals - len(means))) / n_evals


def final_scores(model: Any, config: Experiment, episodes: int) -> list[float]:
    """The greedy scores of ``model`` on ``episodes`` selection seeds (the same seeds in every trial)."""
    seeds = held_out_seeds(episodes, SELECTION_SEED_BASE)
    return [float(s) for s in run_episodes(model, config, seeds, normalize=ObservationStats.of(model))]


def final_score(model: Any, config: Experiment, episodes: int) -> float:
    """The mean greedy score of ``model`` over ``episodes`` episodes on the selection seeds."""
    return float(np.mean(final_scores(model, config, episodes)))


def aggregate(values: list[float], how: str) -> float:
    """The seeds' values combined: ``worst`` (min), ``mean`` or ``mean_minus_std`` (population std)."""
    if not values:
        return 0.0
    mean = sum(values) / len(values)
    if how == "worst":
        return min(values)
    if how == "mean":
        return mean
    if how == "mean_minus_std":
        return mean - (sum((v - mean) ** 2 for v in values) / len(values)) ** 0.5
    raise ValueError(f"aggregate must be one of {AGGREGATES}, got {how!r}")


def trial_seeds(count: int) -> list[int]:
    """The training seeds of every trial: TRIAL_SEED_BASE + 0 .. count - 1."""
    return [TRIAL_SEED_BASE + index for index in range(count)]


def parameters_finite(model: Any) -> bool:
    return all(bool(th.isfinite(p).all()) for p in model.policy.parameters())


def value_bound(config: Experiment, gamma: float) -> float:
    """Ten times the largest discounted return an episode can give: on CartPole every reward is at most
    max(1, |env.terminal_reward|) in size, so no true value exceeds that over (1 - gamma). Another
    task's rewards have no such bound here (LunarLander's reach 100 a step): no bound."""
    if config.env.id != PAPER_TASK:
        return float("inf")
    reward = max(1.0, abs(config.env.terminal_reward or 0.0))
    return 10 * reward / (1 - gamma) if gamma < 1 else float("inf")


def probe_value(model: Any, config: Experiment) -> float:
    """The method's value estimate (max Q, or V) of an all-zeros observation (CartPole upright at rest,
    or a black frame): a diverged network is far off there too."""
    probe = np.zeros((1, *model.observation_space.shape), dtype=model.observation_space.dtype)
    return float(np.abs(state_values(model, get_method(config.method), probe)).max())


class TrialGuard:
    """PeriodicEval's ``on_result`` in a trial: stop on NaN/inf parameters or diverged value
    estimates; report and prune.

    :param trial: the Optuna trial.
    :param finished: the values of the trial's seeds already trained.
    :param seed_index: which of the trial's seeds this is (its reports start at seed_index * n_evals).
    :param study: the study definition (schedule length and aggregate).
    :param config: the trial's experiment, for the value bound (:func:`value_bound`); None: no bound.
        A Q-learner whose estimates grow without limit (finite, so the NaN check passes) still scores
        about 9 an episode and would otherwise burn its whole budget on every seed.
    :param report: report the evaluations to the pruner (False under the Wilcoxon pruner, whose steps
        are the selection episodes: :func:`run_trial`).
    """

    def __init__(
        self,
        trial: optuna.Trial,
        finished: list[float],
        seed_index: int,
        study: StudyDef,
        config: Experiment | None = None,
        report: bool = True,
    ) -> None:
        self.trial, self.finished, self.study, self.config = trial, list(finished), study, config
        self.report = report
        self.offset = seed_index * study.n_evals
        self.means: list[float] = []
        self.reason: str | None = None

    def __call__(self, result: dict[str, float], model: Any) -> bool:
        if not parameters_finite(model):
            self.reason = f"non-finite network parameters (loss went NaN/inf) by step {result['timesteps']}"
            return False
        if self.config is not None and hasattr(model, "gamma"):
            bound, value = value_bound(self.config, float(model.gamma)), probe_value(model, self.config)
            if value > bound:
                self.reason = (
                    f"value estimates diverged (|value| {value:.3g} > {bound:.3g}, ten times the largest "
                    f"return) by step {result['timesteps']:.0f}"
                )
                return False
        self.means.append(result["mean"])
        step = len(self.means)
        if step > self.study.n_evals or not self.report:
            return True  # the final evaluation after the schedule: no report
        running = sum(self.means) / step
        self.trial.report(aggregate([*self.finished, running], self.study.aggregate), self.offset + step)
        if self.trial.should_prune():
            self.reason = f"pruned by the median rule at evaluation {self.offset + step}"
            return False
        return True


def run_trial(
    study: StudyDef, trial: optuna.Trial, trials_dir: Path, seeds: list[int], episodes: bool = False
) -> float:
    """Train the trial's config on each seed with periodic evaluations; the seeds' aggregate.

    Each seed's value goes into the trial's user attribute ``seed_values`` as soon as it is known
    (trials.csv has it as a column); pruning acts on every seed (:class:`TrialGuard`).

    :param episodes: report each seed's selection episodes instead (``objective: final``): episode k of
        seed i at step i * final_episodes + k, the same reset seed in every trial, so Optuna's
        WilcoxonPruner pairs them with the best trial's; a seed whose episodes are significantly worse
        stops the trial before the next seed trains.
    """
    config = build_config(study, suggest(trial, study.space), f"{study.method}-trial-{trial.number}")
    trial.set_user_attr("seeds", list(seeds))
    values: list[float] = []
    walls: list[float] = []
    for index, seed in enumerate(seeds):
        guard = TrialGuard(trial, values, index, study, config, report=not episodes)
        evaluation = PeriodicEval(config, study.eval_every, study.eval_episodes, on_result=guard, final=True)
        run_dir = trials_dir / f"trial-{trial.number}" / f"seed-{seed}"
        train(config, seed, run_dir, force=True, progress_bar=False, callbacks=[evaluation])
        if guard.reason:
            trial.set_user_attr("reason", guard.reason)
            raise optuna.TrialPruned(guard.reason)
        if study.objective == "final":
            scores = final_scores(evaluation.model, config, study.final_episodes)
            values.append(float(np.mean(scores)))
            if episodes:
                for k, score in enumerate(scores):
                    trial.report(score, index * study.final_episodes + k)
                if index < len(seeds) - 1 and trial.should_prune():
                    trial.set_user_attr("seed_values", [round(value, 3) for value in values])
                    reason = f"pruned by the Wilcoxon rule after seed {index + 1} of {len(seeds)}"
                    trial.set_user_attr("reason", reason)
                    raise optuna.TrialPruned(reason)
        else:
            values.append(objective_value(evaluation.results, study.n_evals))
        trial.set_user_attr("seed_values", [round(value, 3) for value in values])
        walls.append(training_seconds(run_dir) or 0.0)
        trial.set_user_attr("seed_walls", [round(wall, 2) for wall in walls])
    if study.wall_limit is not None:  # TPE samples away from infeasible trials; best_trial skips them
        trial.set_constraint("wall", float(np.median(walls)) - study.wall_limit)
    return aggregate(values, study.aggregate)
