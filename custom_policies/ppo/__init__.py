"""The paper's PPO: :class:`PaperPPO`, its policy and its reward-to-go rollout buffer."""

from custom_policies.ppo.buffers import RewardToGoRolloutBuffer
from custom_policies.ppo.policies import PaperActorCriticPolicy
from custom_policies.ppo.ppo import PaperPPO

__all__ = ["PaperActorCriticPolicy", "PaperPPO", "RewardToGoRolloutBuffer"]
