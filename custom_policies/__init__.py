"""Stable-Baselines3 extensions for the paper's methods, each in one small module."""

from custom_policies.dqn import PaperDQN
from custom_policies.extractors import PaperCNN
from custom_policies.policies import DuelingQNetwork, PaperActorCriticPolicy, PaperQPolicy
from custom_policies.ppo import PaperPPO, RewardToGoRolloutBuffer

__all__ = [
    "DuelingQNetwork",
    "PaperActorCriticPolicy",
    "PaperCNN",
    "PaperDQN",
    "PaperPPO",
    "PaperQPolicy",
    "RewardToGoRolloutBuffer",
]
