"""From a resolved :class:`~harness.config.Experiment` to an SB3 model: names become classes here."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv

from harness.config import Experiment
from harness.methods import ACTIVATIONS, EXTRACTORS, OPTIMIZERS, POLICY_KEYWORDS, get_method
from harness.schema import SCHEDULE


def schedule(value: Any) -> Any:
    """``lin_X`` -> SB3's linear schedule from X down to 0 over training, as rl-zoo3 reads it."""
    if isinstance(value, str) and (match := SCHEDULE.match(value)):
        return LinearSchedule(float(match.group(1)), 0.0, 1.0)
    return value


def policy_kwargs(config: Experiment) -> dict[str, Any]:
    """The resolved policy section as SB3 policy keyword arguments."""
    kwargs: dict[str, Any] = {}
    for key, value in config.policy.items():
        if key == "activation":
            value = ACTIVATIONS[value]
        elif key == "optimizer":
            value = OPTIMIZERS[value]
        elif key == "extractor":
            value = EXTRACTORS[value]
        elif key == "optimizer_kwargs":
            value = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
        kwargs[POLICY_KEYWORDS[key]] = value
    kwargs.setdefault("normalize_images", not config.pixels)  # configs written before 2026-12-14 lack it
    return kwargs


def algo_kwargs(config: Experiment) -> dict[str, Any]:
    """The resolved algo section as SB3 keyword arguments: schedules built, lists made tuples."""
    kwargs = {key: schedule(value) for key, value in config.algo.items()}
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    return kwargs


def build_model(config: Experiment, env: VecEnv, seed: int, device: str = "cpu") -> BaseAlgorithm:
    """A fresh model of the experiment's method on ``env``."""
    method = get_method(config.method)
    return method.algo_class(
        method.policy,
        env,
        seed=seed,
        device=device,
        verbose=0,
        policy_kwargs=policy_kwargs(config),
        **algo_kwargs(config),
    )
