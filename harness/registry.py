"""Methods: an experiment's ``method`` names an algorithm class, its policy and the defaults it implies."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import torch as th
from sb3_contrib import QRDQN, TRPO
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.torch_layers import NatureCNN
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from custom_policies import PaperCNN, PaperDQN, PaperPPO
from custom_policies.fast import ChunkedRMSprop
from harness.config import SCHEDULE
from harness.errors import HarnessError


@dataclass(frozen=True)
class Method:
    algo_class: type[BaseAlgorithm]
    policy: str
    summary: str
    algo_defaults: Mapping[str, Any] = field(default_factory=dict)
    policy_defaults: Mapping[str, Any] = field(default_factory=dict)

    @property
    def policy_class(self) -> type:
        return self.algo_class.policy_aliases[self.policy]


METHODS: dict[str, Method] = {
    "dqn": Method(PaperDQN, "PaperQPolicy", "the paper's DQN: no target network", {"target_mode": "online"}),
    "ddqn": Method(PaperDQN, "PaperQPolicy", "Double DQN", {"target_mode": "double"}),
    "dueling-ddqn": Method(
        PaperDQN, "PaperQPolicy", "Dueling Double DQN", {"target_mode": "double"}, {"dueling": True}
    ),
    "ppo": Method(PaperPPO, "MlpPolicy", "the paper's PPO: two optimizers, 80/80 full-batch iterations"),
    "sb3-ppo": Method(PPO, "MlpPolicy", "Stable-Baselines3 PPO"),
    "sb3-dqn": Method(DQN, "MlpPolicy", "Stable-Baselines3 DQN"),
    "qrdqn": Method(QRDQN, "MlpPolicy", "sb3-contrib QR-DQN"),
    "trpo": Method(TRPO, "MlpPolicy", "sb3-contrib TRPO"),
}

# Arguments the harness itself passes; an experiment may not set them.
_RESERVED = {
    "self",
    "policy",
    "env",
    "policy_kwargs",
    "seed",
    "device",
    "verbose",
    "tensorboard_log",
    "_init_setup_model",
}
# policy section key -> SB3 policy keyword.
_POLICY_KWARGS = {
    "net_arch": "net_arch",
    "activation": "activation_fn",
    "init": "init",
    "dueling": "dueling",
    "optimizer": "optimizer_class",
    "optimizer_kwargs": "optimizer_kwargs",
    "ortho_init": "ortho_init",
    "n_quantiles": "n_quantiles",
    "extractor": "features_extractor_class",
}
_EXTRACTORS = {"paper": PaperCNN, "nature": NatureCNN}
_ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}
_OPTIMIZERS = {
    "adam": th.optim.Adam,
    "rmsprop": ChunkedRMSprop,  # torch's arithmetic, bit for bit, without 0.5 GB temporaries
    "sgd": th.optim.SGD,
    "adamw": th.optim.AdamW,
}


def accepted_kwargs(cls: type) -> set[str]:
    """Keyword arguments ``cls(...)`` accepts, following ``**kwargs`` up the class hierarchy."""
    names: set[str] = set()
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        params = inspect.signature(init).parameters.values()
        names |= {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return names - _RESERVED


def get_method(name: str, source: str = "config") -> Method:
    if name not in METHODS:
        raise HarnessError(f"{source}: unknown method {name!r}; known: {', '.join(METHODS)}")
    return METHODS[name]


def check_method_keys(config: dict[str, Any], source: str) -> None:
    """Every algo key must be an argument of the method's class, every policy key one of its policy."""
    method = get_method(config["method"], source)
    allowed = accepted_kwargs(method.algo_class)
    for key in config["algo"]:
        if key not in allowed:
            raise HarnessError(
                f"{source}: unknown key algo.{key} for method {config['method']} "
                f"({method.algo_class.__name__}); allowed: {', '.join(sorted(allowed))}"
            )
    policy_allowed = accepted_kwargs(method.policy_class)
    for key in config.get("policy", {}):
        if _POLICY_KWARGS[key] not in policy_allowed:
            raise HarnessError(
                f"{source}: policy.{key} is not supported by method {config['method']} "
                f"({method.policy_class.__name__})"
            )


def _schedule(value: Any) -> Any:
    """``lin_X`` -> SB3's linear schedule from X down to 0 over training, as rl-zoo3 reads it."""
    if isinstance(value, str) and (match := SCHEDULE.match(value)):
        return LinearSchedule(float(match.group(1)), 0.0, 1.0)
    return value


def policy_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The experiment's policy section as SB3 policy keyword arguments."""
    method = get_method(config["method"])
    section = {**method.policy_defaults, **config.get("policy", {})}
    kwargs: dict[str, Any] = {}
    for key, value in section.items():
        if key == "activation":
            value = _ACTIVATIONS[value]
        elif key == "optimizer":
            value = _OPTIMIZERS[value]
        elif key == "extractor":
            value = _EXTRACTORS[value]
        elif key == "optimizer_kwargs":
            value = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
        kwargs[_POLICY_KWARGS[key]] = value
    if config["env"].get("observation") == "pixels":
        kwargs["normalize_images"] = False  # binarised frames are already 0/1
    return kwargs


def algo_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The experiment's algo section, with the method's defaults beneath it and schedules resolved."""
    method = get_method(config["method"])
    merged = {**method.algo_defaults, **config["algo"]}
    if isinstance(merged.get("train_freq"), list):
        merged["train_freq"] = tuple(merged["train_freq"])
    return {key: _schedule(value) for key, value in merged.items()}


def build_model(config: dict[str, Any], env: VecEnv, seed: int, device: str = "cpu") -> BaseAlgorithm:
    """A fresh model of the experiment's method on ``env``."""
    method = get_method(config["method"])
    return method.algo_class(
        method.policy,
        env,
        seed=seed,
        device=device,
        verbose=0,
        policy_kwargs=policy_kwargs(config),
        **algo_kwargs(config),
    )


def load_model(config: dict[str, Any], path: str, device: str = "cpu") -> BaseAlgorithm:
    return get_method(config["method"]).algo_class.load(path, device=device)
