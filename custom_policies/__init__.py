"""Stable-Baselines3 extensions for the paper's methods, in SB3's layout: one folder per algorithm.

``dqn/`` (PaperDQN, its Q-networks and policy), ``ppo/`` (PaperPPO, its policy and rollout buffer;
LeanPPO: SB3's PPO with its update's gradients written out), ``qrdqn/`` (LeanQRDQN: sb3-contrib's
QR-DQN with its network's gradient written out, and its policy), ``trpo/`` (LeanTRPO: sb3-contrib's
TRPO on the lean rollout forward), ``greedy`` (greedy test actions, batched without changing one),
``extractors`` (PaperCNN, SmallCNN, KeypointCNN), ``optimizers`` (ChunkedRMSprop),
``flat`` and ``dense`` (flat optimizer buffers, written-out dense backward), ``lean`` (mode switches,
denormals, the short greedy predict), ``flushing`` (SB3's DQN and sb3-contrib's QR-DQN with
denormals flushed), ``initializers`` (Keras weight init), ``precision`` (autocast dtype),
``memory`` (glibc heap setting), ``metrics`` (the algorithm-logger contract).
Nothing here imports the harness.
"""

from custom_policies.dqn import DuelingQNetwork, PaperDQN, PaperQPolicy
from custom_policies.extractors import KeypointCNN, PaperCNN, SmallCNN
from custom_policies.ppo import PaperActorCriticPolicy, PaperPPO, RewardToGoRolloutBuffer

__all__ = [
    "DuelingQNetwork",
    "KeypointCNN",
    "PaperActorCriticPolicy",
    "PaperCNN",
    "PaperDQN",
    "PaperPPO",
    "PaperQPolicy",
    "RewardToGoRolloutBuffer",
    "SmallCNN",
]
