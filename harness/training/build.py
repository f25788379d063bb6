"""From a resolved :class:`~harness.config.experiment.Experiment` to an SB3 model: names become classes."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv

from custom_policies.speed.optimizers import flat_counterpart, optimizer_options
from harness.config.experiment import Experiment
from harness.config.methods import ACTIVATIONS, EXTRACTORS, OPTIMIZERS, POLICY_KEYWORDS, get_method
from harness.config.schema import SCHEDULE
from harness.core.errors import HarnessError


def check_device(device: str) -> None:
    """``cpu``, ``cuda``, ``cuda:N``, ``auto`` or another torch device string; else one clear error."""
    if device == "auto":
        return
    try:
        th.device(device)
    except RuntimeError:
        raise HarnessError(f"--device must be cpu, cuda, cuda:N or auto, got {device!r}") from None


def _available_memory() -> int:
    """Bytes of memory available now (Linux's MemAvailable), else the machine's total."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def check_replay_memory(config: Experiment, observation_space: spaces.Space[Any]) -> None:
    """Refuse a replay buffer whose observations alone would not fit in the memory available now."""
    size = config.algo.get("buffer_size")
    if not size or observation_space.shape is None or observation_space.dtype is None:
        return
    per_observation = int(np.prod(observation_space.shape)) * observation_space.dtype.itemsize
    copies = 1 if config.algo.get("optimize_memory_usage") else 2  # obs and next_obs
    need, available = int(size) * per_observation * copies, _available_memory()
    if need > available:
        raise HarnessError(
            f"algo.buffer_size {size} needs {need / 2**30:.1f} GiB for its observations, but "
            f"{available / 2**30:.1f} GiB is available; use a smaller buffer"
        )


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
            value = flat_counterpart(OPTIMIZERS[value])  # torch's Adam -> FlatAdam: the same bits
        elif key == "extractor":
            value = EXTRACTORS[value]
        elif key == "optimizer_kwargs":
            value = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
        kwargs[POLICY_KEYWORDS[key]] = value
    kwargs.setdefault("normalize_images", not config.pixels)  # older run folders' configs lack it
    if "optimizer_class" in kwargs and "optimizer_kwargs" in kwargs:
        kwargs["optimizer_kwargs"] = optimizer_options(kwargs["optimizer_class"], kwargs["optimizer_kwargs"])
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
