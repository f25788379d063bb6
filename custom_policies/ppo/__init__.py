"""The paper's PPO (:class:`PaperPPO`, its policy and its reward-to-go rollout buffer) and SB3's PPO
on the lean path (:class:`LeanPPO`)."""

from custom_policies.ppo.buffers import RewardToGoRolloutBuffer
from custom_policies.ppo.lean_ppo import LeanPPO
from custom_policies.ppo.policies import PaperActorCriticPolicy
from custom_policies.ppo.ppo import PaperPPO

__all__ = ["LeanPPO", "PaperActorCriticPolicy", "PaperPPO", "RewardToGoRolloutBuffer"]
