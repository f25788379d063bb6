"""Study definitions (``studies/METHOD.yaml``) and the trial objective: periodic evaluations, pruned.

A study file names a base experiment, the trial budget and evaluation schedule, and a search space:

    space:
      algo.learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
      algo.batch_size: {type: categorical, choices: [32, 64, 128]}
      policy.net_arch: {type: categorical, choices: {"64x64": [64, 64], "256x256": [256, 256]}}
      optimizer:            # no dot: a bundle, each choice sets several keys
        type: categorical
        choices: {adam: {policy.optimizer: adam}, rmsprop: {policy.optimizer: rmsprop}}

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
The limit is this machine's: half the zoo row's median wall in a reproduce run.

``trial.test`` (optional) is merged into the experiment's ``test`` section, e.g. ``{batch: 10}``:
the periodic evaluations then play their episodes side by side (harness.episodes), a speed
setting that the tuned row and its best.yaml carry on.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import torch as th

from harness.budget import PeriodicEval
from harness.config import Experiment, find_yaml, load_raw, set_key, validate
from harness.episodes import SELECTION_SEED_BASE, TRIAL_SEED_BASE, held_out_seeds, run_episodes
from harness.errors import HarnessError
from harness.methods import METHODS, get_method
from harness.rundata import training_seconds
from harness.schema import is_number
from harness.yamlio import read_mapping

STUDIES_DIR = Path(__file__).resolve().parent.parent / "studies"
PARAM_TYPES = ("float", "int", "categorical")
AGGREGATES = ("worst", "mean", "mean_minus_std")
OBJECTIVES = ("schedule", "final")


@dataclass(frozen=True)
class StudyDef:
    method: str
    base: str
    budget: dict[str, Any]
    eval_every: int
    eval_episodes: int
    space: dict[str, dict[str, Any]]
    pruner: dict[str, int]
    source: str
    seeds: int = 1
    aggregate: str = "worst"
    zoo: str | None = None  # the zoo row the tuned row is compared with (its baselines, the report)
    test: dict[str, Any] | None = None  # trial.test: merged into the experiment's test section
    objective: str = "schedule"  # a seed's value: the schedule's mean, or the final policy's score
    final_episodes: int = 50  # episodes of the final policy's score (objective: final)
    wall_limit: float | None = None  # seconds: a trial over it (median seed training wall) is infeasible

    @property
    def n_evals(self) -> int:
        return max(1, int(self.budget["timesteps"]) // self.eval_every)


def _check_param(source: str, name: str, spec: Any) -> None:
    where = f"{source}: space.{name}"
    if not isinstance(spec, dict) or spec.get("type") not in PARAM_TYPES:
        raise HarnessError(f"{where}: needs type, one of {PARAM_TYPES}")
    if spec["type"] in ("float", "int"):
        low, high = spec.get("low"), spec.get("high")
        if not (is_number(low) and is_number(high) and low < high):
            raise HarnessError(f"{where}: needs numeric low < high, got low={low!r} high={high!r}")
        if spec.get("log") and low <= 0:
            raise HarnessError(f"{where}: a log scale needs low > 0, got {low!r}")
        unknown = set(spec) - {"type", "low", "high", "log", "step"}
    else:
        choices = spec.get("choices")
        if not isinstance(choices, (list, dict)) or not choices:
            raise HarnessError(f"{where}: needs choices, a non-empty list or a mapping of label to value")
        if "." not in name and not (
            isinstance(choices, dict) and all(isinstance(v, dict) for v in choices.values())
        ):
            raise HarnessError(
                f"{where}: a bundle (a name without a dot) needs choices label: {{key: value}}"
            )
        unknown = set(spec) - {"type", "choices"}
    if unknown:
        raise HarnessError(f"{where}: unknown field {sorted(unknown)[0]!r}")


def load_study(method: str) -> StudyDef:
    """Parse and check ``studies/METHOD.yaml`` (or a study YAML's path); errors name the file and key."""
    path = find_yaml(method, STUDIES_DIR, "study")
    source = str(path)
    data = read_mapping(path)
    allowed = {"method", "base", "zoo", "trial", "space", "pruner"}
    for key in data:
        if key not in allowed:
            raise HarnessError(f"{source}: unknown key {key!r}; allowed: {', '.join(sorted(allowed))}")
    for key in ("method", "base", "trial", "space"):
        if key not in data:
            raise HarnessError(f"{source}: missing required key {key!r}")
    if data["method"] not in METHODS:
        raise HarnessError(f"{source}: method must be one of {', '.join(METHODS)}, got {data['method']!r}")
    trial = data["trial"]
    if not isinstance(trial, dict) or not isinstance(trial.get("budget", {}).get("timesteps"), int):
        raise HarnessError(f"{source}: trial.budget.timesteps must be an integer (the evaluation schedule)")
    for key in ("eval_every", "eval_episodes"):
        if not isinstance(trial.get(key), int) or trial[key] <= 0:
            raise HarnessError(f"{source}: trial.{key} must be a positive integer, got {trial.get(key)!r}")
    keys = {
        "budget",
        "eval_every",
        "eval_episodes",
        "seeds",
        "aggregate",
        "test",
        "objective",
        "final_episodes",
        "wall_limit",
    }
    unknown = set(trial) - keys
    if unknown:
        raise HarnessError(f"{source}: unknown key trial.{sorted(unknown)[0]}")
    seeds, how = trial.get("seeds", 1), trial.get("aggregate", "worst")
    if not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1:
        raise HarnessError(f"{source}: trial.seeds must be a positive integer, got {seeds!r}")
    if how not in AGGREGATES:
        raise HarnessError(f"{source}: trial.aggregate must be one of {', '.join(AGGREGATES)}, got {how!r}")
    objective, final_episodes = trial.get("objective", "schedule"), trial.get("final_episodes", 50)
    if objective not in OBJECTIVES:
        raise HarnessError(
            f"{source}: trial.objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}"
        )
    if not isinstance(final_episodes, int) or isinstance(final_episodes, bool) or final_episodes < 1:
        raise HarnessError(
            f"{source}: trial.final_episodes must be a positive integer, got {final_episodes!r}"
        )
    wall_limit = trial.get("wall_limit")
    if wall_limit is not None and (not is_number(wall_limit) or wall_limit <= 0):
        raise HarnessError(
            f"{source}: trial.wall_limit must be a positive number of seconds, got {wall_limit!r}"
        )
    if not isinstance(trial.get("test", {}), dict):
        raise HarnessError(f"{source}: trial.test must be a mapping of test keys, e.g. {{batch: 10}}")
    if not isinstance(data["space"], dict) or not data["space"]:
        raise HarnessError(f"{source}: space must be a non-empty mapping of parameters")
    for name, spec in data["space"].items():
        _check_param(source, name, spec)
    study = StudyDef(
        data["method"],
        data["base"],
        trial["budget"],
        trial["eval_every"],
        trial["eval_episodes"],
        data["space"],
        data.get("pruner", {}),
        source,
        seeds,
        how,
        data.get("zoo"),
        trial.get("test"),
        objective,
        final_episodes,
        None if wall_limit is None else float(wall_limit),
    )
    if study.zoo is not None:
        load_raw(study.zoo)  # an unknown experiment name fails here, naming it
    build_config(study, first_choices(study.space))  # keys must exist
    return study


def first_choices(space: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """A value of every parameter of ``space``: each range's low end, each categorical's first choice."""
    return {name: _first_choice(spec) for name, spec in space.items()}


def _first_choice(spec: dict[str, Any]) -> Any:
    if spec["type"] != "categorical":
        return spec["low"]
    choices = spec["choices"]
    return next(iter(choices)) if isinstance(choices, dict) else choices[0]


def suggest(trial: optuna.Trial, space: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Optuna's sampled value (a label for mapped choices) of every parameter."""
    params = {}
    for name, spec in space.items():
        if spec["type"] == "float":
            params[name] = trial.suggest_float(name, spec["low"], spec["high"], log=spec.get("log", False))
        elif spec["type"] == "int":
            params[name] = trial.suggest_int(
                name, spec["low"], spec["high"], log=spec.get("log", False), step=spec.get("step", 1)
            )
        else:
            choices = spec["choices"]
            params[name] = trial.suggest_categorical(
                name, list(choices) if isinstance(choices, dict) else choices
            )
    return params


def overrides_for(study: StudyDef, params: dict[str, Any]) -> dict[str, Any]:
    """Config paths and values for sampled params: labels resolved, bundles expanded."""
    values: dict[str, Any] = {}
    for name, value in params.items():
        choices = study.space[name].get("choices")
        resolved = choices[value] if isinstance(choices, dict) else value
        if "." in name:
            values[name] = resolved
        else:
            values.update(resolved)
    return values


def space_params(study: StudyDef, overrides: dict[str, Any], source: str) -> dict[str, Any]:
    """The inverse of :func:`overrides_for`: Optuna's params (labels for mapped choices) for config
    values, e.g. a tuned experiment's ``provenance.params``, to enqueue as a study's first trial.

    :param source: what the values come from, for the error when one is missing or not a choice.
    """
    params: dict[str, Any] = {}
    for name, spec in study.space.items():
        choices = spec.get("choices")
        if "." not in name and isinstance(choices, dict):  # a bundle: every key and value must match
            match = [label for label, bundle in choices.items() if overrides.items() >= bundle.items()]
        elif name not in overrides:
            raise HarnessError(f"{source} has no value for space.{name}")
        elif isinstance(choices, dict):
            match = [label for label, value in choices.items() if value == overrides[name]]
        elif isinstance(choices, list):
            match = [value for value in choices if value == overrides[name]]
        else:
            low, high, value = spec["low"], spec["high"], overrides[name]
            if not (is_number(value) and low <= value <= high):
                raise HarnessError(f"{source}: {name}={value!r} is outside space.{name} [{low}, {high}]")
            match = [value]
        if not match:
            raise HarnessError(f"{source}: no choice of space.{name} matches its values")
        params[name] = match[0]
    return params


def trial_raw(study: StudyDef, params: dict[str, Any]) -> dict[str, Any]:
    """The base experiment's YAML mapping with the trial budget and the sampled params applied."""
    raw, _ = load_raw(study.base)
    raw["budget"] = {**study.budget, "episodes": None}
    if study.test:
        raw["test"] = {**(raw.get("test") or {}), **study.test}
    for path, value in overrides_for(study, params).items():
        set_key(raw, path, value, f"{study.source}: space.{path}")
    return raw


def build_config(study: StudyDef, params: dict[str, Any], name: str = "trial") -> Experiment:
    """The resolved experiment of a trial with ``params``."""
    return validate(trial_raw(study, params), f"{study.source} trial", name)


def objective_value(results: list[dict[str, float]], n_evals: int) -> float:
    """Mean over the n_evals scheduled evaluations; slots after training stopped take the final one."""
    means = [r["mean"] for r in results][:n_evals]
    if not means:
        return 0.0
    return sum(means + [means[-1]] * (n_evals - len(means))) / n_evals


def final_score(model: Any, config: Experiment, episodes: int) -> float:
    """The mean greedy score of ``model`` over ``episodes`` episodes on the selection seeds."""
    return float(np.mean(run_episodes(model, config, held_out_seeds(episodes, SELECTION_SEED_BASE))))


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
    """Ten times the largest discounted return an episode can give: every reward is at most
    max(1, |env.terminal_reward|) in size, so no true value exceeds that over (1 - gamma)."""
    reward = max(1.0, abs(config.env.terminal_reward or 0.0))
    return 10 * reward / (1 - gamma) if gamma < 1 else float("inf")


def probe_value(model: Any, config: Experiment) -> float:
    """The method's value estimate (max Q, or V) of an all-zeros observation (CartPole upright at rest,
    or a black frame): a diverged network is far off there too."""
    from harness.callbacks import state_values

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
    """

    def __init__(
        self,
        trial: optuna.Trial,
        finished: list[float],
        seed_index: int,
        study: StudyDef,
        config: Experiment | None = None,
    ) -> None:
        self.trial, self.finished, self.study, self.config = trial, list(finished), study, config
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
        if step > self.study.n_evals:
            return True  # the final evaluation after the schedule: no report
        running = sum(self.means) / step
        self.trial.report(aggregate([*self.finished, running], self.study.aggregate), self.offset + step)
        if self.trial.should_prune():
            self.reason = f"pruned by the median rule at evaluation {self.offset + step}"
            return False
        return True


def run_trial(study: StudyDef, trial: optuna.Trial, trials_dir: Path, seeds: list[int]) -> float:
    """Train the trial's config on each seed with periodic evaluations; the seeds' aggregate.

    Each seed's value goes into the trial's user attribute ``seed_values`` as soon as it is known
    (trials.csv has it as a column); pruning acts on every seed (:class:`TrialGuard`).
    """
    from harness.train import train

    config = build_config(study, suggest(trial, study.space), f"{study.method}-trial-{trial.number}")
    trial.set_user_attr("seeds", list(seeds))
    values: list[float] = []
    walls: list[float] = []
    for index, seed in enumerate(seeds):
        guard = TrialGuard(trial, values, index, study, config)
        evaluation = PeriodicEval(config, study.eval_every, study.eval_episodes, on_result=guard, final=True)
        run_dir = trials_dir / f"trial-{trial.number}" / f"seed-{seed}"
        train(config, seed, run_dir, force=True, progress_bar=False, callbacks=[evaluation])
        if guard.reason:
            trial.set_user_attr("reason", guard.reason)
            raise optuna.TrialPruned(guard.reason)
        if study.objective == "final":
            values.append(final_score(evaluation.model, config, study.final_episodes))
        else:
            values.append(objective_value(evaluation.results, study.n_evals))
        trial.set_user_attr("seed_values", [round(value, 3) for value in values])
        walls.append(training_seconds(run_dir) or 0.0)
        trial.set_user_attr("seed_walls", [round(wall, 2) for wall in walls])
    if study.wall_limit is not None:  # TPE samples away from infeasible trials; best_trial skips them
        trial.set_constraint("wall", float(np.median(walls)) - study.wall_limit)
    return aggregate(values, study.aggregate)
