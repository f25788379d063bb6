"""Study definitions (``studies/METHOD.yaml``): the base experiment, the trial budget and the search space.

A study file names a base experiment, the trial budget and evaluation schedule, and a search space:

    space:
      algo.learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
      algo.batch_size: {type: categorical, choices: [32, 64, 128]}
      policy.net_arch: {type: categorical, choices: {"64x64": [64, 64], "256x256": [256, 256]}}
      optimizer:            # no dot: a bundle, each choice sets several keys
        type: categorical
        choices: {adam: {policy.optimizer: adam}, rmsprop: {policy.optimizer: rmsprop}}

The trial objective that scores a configuration is :mod:`harness.tuning.objective`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna

from harness.config.experiment import Experiment, find_yaml, load_raw, resolve, set_key
from harness.config.methods import METHODS
from harness.config.schema import is_number
from harness.core.errors import HarnessError
from harness.core.yamlio import read_mapping

STUDIES_DIR = Path(__file__).resolve().parents[2] / "studies"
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
    enqueue: tuple[str, ...] = ()  # experiments whose params are tried first (the known good configs)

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


def studies_dir(task: str = "cartpole") -> Path:
    """Where a task's study files are: studies/ for CartPole (the paper's), studies/TASK/ for another."""
    return STUDIES_DIR if task == "cartpole" else STUDIES_DIR / task


def load_study(method: str, task: str = "cartpole") -> StudyDef:
    """Parse and check ``studies/METHOD.yaml`` (``studies/TASK/METHOD.yaml`` for another task than
    CartPole, or a study YAML's path); errors name the file and key."""
    path = find_yaml(method, studies_dir(task), "study" if task == "cartpole" else f"{task} study")
    source = str(path)
    data = read_mapping(path)
    allowed = {"method", "base", "zoo", "trial", "space", "pruner", "enqueue"}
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
    enqueue = data.get("enqueue", [])
    if not isinstance(enqueue, list) or not all(isinstance(name, str) for name in enqueue):
        raise HarnessError(f"{source}: enqueue must be a list of experiment names, got {enqueue!r}")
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
        tuple(enqueue),
    )
    for name in (study.zoo, *study.enqueue):
        if name is not None:
            load_raw(name)  # an unknown experiment name fails here, naming it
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
    return resolve(trial_raw(study, params), f"{study.source} trial", name)
