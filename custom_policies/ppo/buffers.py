"""The paper's PPO value targets: the discounted reward-to-go, in an SB3 RolloutBuffer."""

from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3.common.buffers import RolloutBuffer


class RewardToGoRolloutBuffer(RolloutBuffer):
    """SB3's GAE advantages, with value targets replaced by the discounted reward-to-go.

    R_t = r_t + gamma * R_{t+1} within an episode; at the rollout's end R_T is the critic's value
    of the next state (0 if that step terminated). SB3 already adds gamma * V(s_T) to the reward
    of a step truncated at the time limit, so truncation bootstraps too.
    """

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        super().compute_returns_and_advantage(last_values, dones)
        future = last_values.clone().cpu().numpy().flatten() * (1.0 - dones.astype(np.float32))
        for step in reversed(range(self.buffer_size)):
            if step < self.buffer_size - 1:
                future = future * (1.0 - self.episode_starts[step + 1])
            future = self.rewards[step] + self.gamma * future
            self.returns[step] = future
