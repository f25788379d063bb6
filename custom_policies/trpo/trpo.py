"""sb3-contrib's TRPO (method ``trpo``) whose rollouts take the lean actor-critic forward, bit for bit."""

from __future__ import annotations

from typing import ClassVar

from sb3_contrib import TRPO
from stable_baselines3.common.policies import BasePolicy

from custom_policies.ppo.policies import PaperActorCriticPolicy
from custom_policies.speed.lean import RefusesNanRollouts


class LeanTRPO(RefusesNanRollouts, TRPO):
    """sb3-contrib's TRPO, unchanged but for its ``MlpPolicy``.

    That is :class:`~custom_policies.ppo.policies.PaperActorCriticPolicy` with its default init,
    SB3's own: SB3's ``ActorCriticPolicy`` whose forward at each env step runs without module dispatch
    or a distribution object (the same actions, values and log-probabilities, bit for bit), and
    without the per-step mode switches and checks. TRPO's update (conjugate gradient, line search,
    critic steps) is sb3-contrib's own; so the weights after training are TRPO's bit for bit (tested).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **TRPO.policy_aliases,
        "MlpPolicy": PaperActorCriticPolicy,
    }
