"""Two per-step costs of SB3's policies removed without changing a result: mode switches, checks.

SB3 switches a policy to eval mode at every ``predict`` and to train mode at every ``train()``; each
switch walks every submodule. torch.distributions validates every distribution it builds and every
sample it scores; SB3 builds one Categorical per env step and per update iteration. Neither changes
a number: the mode of a network without dropout or batch norm is a flag, and validation only checks.
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import BaseModel


class SkipsRedundantModeSwitch(BaseModel):
    """Mixin for an SB3 policy: ``set_training_mode`` does nothing when the policy is already in ``mode``.

    The policy's own ``training`` flag, which SB3 sets with its networks', tells whether anything
    would change. With train_freq 1 that is two walks over every submodule saved per env step.
    """

    def set_training_mode(self, mode: bool) -> None:
        if mode != self.training:
            super().set_training_mode(mode)


class UncheckedCategoricalDistribution(CategoricalDistribution):
    """SB3's categorical distribution, built without torch.distributions' argument validation.

    The logits SB3 passes are a network's output and the actions scored are the distribution's own
    samples or the rollout's, so the checks can only pass; the arithmetic is torch's Categorical.
    """

    def proba_distribution(self, action_logits: th.Tensor) -> UncheckedCategoricalDistribution:
        self.distribution = th.distributions.Categorical(logits=action_logits, validate_args=False)
        return self

    @classmethod
    def replacing(cls, distribution: Any) -> Any:
        """``distribution`` itself, or the unchecked one of its size where it is SB3's categorical."""
        if type(distribution) is CategoricalDistribution:
            return cls(distribution.action_dim)
        return distribution
