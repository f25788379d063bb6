"""SB3's VecNormalize observation statistics as plain data: the test of a run trained with
``env.normalize`` plays on the statistics its training ended with, frozen, as rl-zoo3's enjoy script
loads them.

SB3 saves a VecNormalize with pickle, and loading a pickle runs code (docs/security.md). A run folder
keeps the statistics in ``normalize.json`` instead: the observations' running mean and variance,
SB3's clip and epsilon. :class:`ObservationStats` applies them with VecNormalize's own arithmetic.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from harness.core.errors import HarnessError

FILENAME = "normalize.json"


@dataclass(frozen=True)
class ObservationStats:
    """VecNormalize's observation normalisation, frozen: (obs - mean) / sqrt(var + epsilon), clipped to
    +-clip, as float32 (``VecNormalize.normalize_obs`` with ``training=False``)."""

    mean: np.ndarray[Any, Any]
    var: np.ndarray[Any, Any]
    clip: float
    epsilon: float

    def __call__(self, obs: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
        scaled = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(scaled, -self.clip, self.clip).astype(np.float32)

    @classmethod
    def of(cls, model: BaseAlgorithm) -> ObservationStats | None:
        """The statistics of ``model``'s VecNormalize as they are now; None if it trains without one."""
        venv = model.get_vec_normalize_env()
        if not isinstance(venv, VecNormalize) or not venv.norm_obs:
            return None
        rms = venv.obs_rms
        assert not isinstance(rms, dict), "Box observations: one running mean"
        return cls(rms.mean.copy(), rms.var.copy(), float(venv.clip_obs), float(venv.epsilon))

    def to_json(self) -> str:
        """``normalize.json``'s text (the caller writes it atomically)."""
        data = {
            "mean": self.mean.tolist(),
            "var": self.var.tolist(),
            "clip": self.clip,
            "epsilon": self.epsilon,
        }
        return json.dumps(data, indent=1) + "\n"

    @classmethod
    def read(cls, run_dir: Path) -> ObservationStats | None:
        """A run folder's statistics; None if it has none. A damaged file is one clear error."""
        path = Path(run_dir) / FILENAME
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text())
            return cls(
                np.asarray(data["mean"], dtype=np.float64),
                np.asarray(data["var"], dtype=np.float64),
                float(data["clip"]),
                float(data["epsilon"]),
            )
        except (ValueError, KeyError, TypeError) as error:
            raise HarnessError(f"{path}: not VecNormalize statistics this harness wrote ({error})") from None
