"""Loading a model.zip without running pickled code.

An SB3 model.zip holds cloudpickled objects in its ``data`` entry (spaces, the policy class, its
keyword arguments, schedules). SB3's ``load`` takes ``custom_objects`` that replace such entries
without unpickling them, and it loads the weights with ``torch.load(weights_only=True)``. So the
harness builds every serialised entry it needs from the run's config.yaml, and refuses a zip that
carries any other one: nothing in the file is unpickled.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from harness.config.experiment import Experiment
from harness.config.methods import get_method
from harness.core.errors import HarnessError
from harness.envs.make import make_vec_env
from harness.training.build import policy_kwargs, schedule

Builder = Callable[[Experiment, dict[str, Any]], Any]


def _spaces(config: Experiment, cache: dict[str, Any]) -> Any:
    if "env" not in cache:
        env = make_vec_env(config, seed=0)
        cache["env"] = (env.observation_space, env.action_space)
        env.close()
    return cache["env"]


def _class_default(config: Experiment, key: str) -> Any:
    return get_method(config.method).class_default(key)


# Each serialised entry SB3 writes for the harness's methods, and how to build it from the config.
# None where SB3's _setup_model (run by load) rebuilds the value anyway, or learn() resets it.
BUILDERS: dict[str, Builder] = {
    "observation_space": lambda config, cache: _spaces(config, cache)[0],
    "action_space": lambda config, cache: _spaces(config, cache)[1],
    "policy_class": lambda config, cache: get_method(config.method).policy_class,
    "policy_kwargs": lambda config, cache: policy_kwargs(config),
    "learning_rate": lambda config, cache: schedule(config.algo["learning_rate"]),
    "clip_range": lambda config, cache: schedule(config.algo["clip_range"]),
    "clip_range_vf": lambda config, cache: schedule(config.algo.get("clip_range_vf")),
    "train_freq": lambda config, cache: _train_freq(config.algo["train_freq"]),
    "replay_buffer_class": lambda config, cache: _class_default(config, "replay_buffer_class"),
    "rollout_buffer_class": lambda config, cache: _class_default(config, "rollout_buffer_class"),
    "lr_schedule": lambda config, cache: None,  # rebuilt from learning_rate
    "exploration_schedule": lambda config, cache: None,  # rebuilt from the exploration_* values
    "_last_obs": lambda config, cache: None,  # training state: learn() resets it
    "_last_episode_starts": lambda config, cache: None,
    "_last_original_obs": lambda config, cache: None,
    "ep_info_buffer": lambda config, cache: None,
    "ep_success_buffer": lambda config, cache: None,
}


def _train_freq(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def serialized_entries(path: Path) -> list[str]:
    """The names of the cloudpickled entries in a model.zip's ``data`` (read as JSON only)."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, OSError) as error:
        raise HarnessError(
            f"{path} is not a readable SB3 model file ({type(error).__name__}: {error})"
        ) from None
    if not isinstance(data, dict):
        raise HarnessError(f"{path}: its data entry is not a mapping")
    return sorted(k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v)


def load_model(config: Experiment, path: Path, device: str = "cpu") -> BaseAlgorithm:
    """The model in ``path``, with every serialised entry built from ``config``, none unpickled."""
    entries = serialized_entries(path)
    unknown = [name for name in entries if name not in BUILDERS]
    if unknown:
        raise HarnessError(
            f"{path} carries a serialised entry the harness does not build ({unknown[0]}); "
            "refusing to unpickle it"
        )
    cache: dict[str, Any] = {}
    custom_objects = {name: BUILDERS[name](config, cache) for name in entries}
    try:
        return get_method(config.method).algo_class.load(path, device=device, custom_objects=custom_objects)
    except (ValueError, RuntimeError, KeyError, zipfile.BadZipFile, OSError) as error:
        raise HarnessError(f"cannot load {path}: {type(error).__name__}: {error}") from None
