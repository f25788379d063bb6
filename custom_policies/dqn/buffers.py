"""SB3's replay buffer, sampling one env's transitions with fewer copies and calls.

Part of the lean forwards (gain 1.21-1.57; the table in :mod:`custom_policies.speed`); off:
``HARNESS_SPEED_OFF=lean``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from custom_policies import speed


class LeanReplayBuffer(ReplayBuffer):
    """SB3's ``ReplayBuffer``, with the same samples and the same random draws, made cheaper.

    - Every array SB3's ``_get_samples`` builds is fresh (fancy indexing and arithmetic copy), so on
      the CPU the tensor uses it in place (``torch.from_numpy``) instead of copying it again.
    - With one env and no VecNormalize (the paper's runs), the rows are taken with ``np.take`` from
      that env's column instead of indexing by (row, env) pairs: the same elements, a third of the
      time. SB3's draw of env indices is still made, so numpy's random stream stays SB3's.
    """

    def to_torch(self, array: np.ndarray, copy: bool = True) -> th.Tensor:
        if self.device.type != "cpu":
            return super().to_torch(array, copy)
        return th.from_numpy(array)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> ReplayBufferSamples:
        if env is not None or self.n_envs != 1 or self.optimize_memory_usage:
            return super()._get_samples(batch_inds, env)
        np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))  # SB3's env indices: all 0

        def rows(array: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
            return np.take(array[:, 0], batch_inds, axis=0)

        dones = rows(self.dones) * (1 - rows(self.timeouts))  # SB3's arithmetic, on the same elements
        data = (
            rows(self.observations),
            rows(self.actions),
            rows(self.next_observations),
            dones.reshape(-1, 1),
            rows(self.rewards).reshape(-1, 1),
        )
        return ReplayBufferSamples(*map(self.to_torch, data))


def lean_buffer_class(algorithm: OffPolicyAlgorithm) -> type[ReplayBuffer] | None:
    """The replay buffer class for ``algorithm``'s ``_setup_model``: :class:`LeanReplayBuffer` where
    SB3 would build its plain ``ReplayBuffer`` (no class given, one-step returns, no dict
    observations), else the class it was given (None: SB3 picks its own)."""
    if (
        speed.enabled("lean")
        and algorithm.replay_buffer_class is None
        and algorithm.n_steps == 1
        and not isinstance(algorithm.observation_space, spaces.Dict)
    ):
        return LeanReplayBuffer
    return algorithm.replay_buffer_class
