"""The paper's PPO (keras.io example): SB3's rollouts, two Adam optimizers, 80/80 full-batch updates."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import BasePolicy

from custom_policies.policies import PaperActorCriticPolicy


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


class PaperPPO(PPO):
    """SB3's PPO with the paper's update: separate actor and critic steps, each with its own Adam.

    Per rollout ("epoch" in the paper): up to ``n_epochs`` full-batch actor iterations on -L_CLIP
    (no entropy bonus), stopping once approx KL(old, new) > 1.5 * target_kl, measured after the step
    as the reference code does; then always ``vf_n_epochs`` full-batch critic iterations on the MSE
    to the reward-to-go. ``learning_rate`` is the actor's, ``vf_learning_rate`` the critic's.
    ``batch_size``, ``ent_coef``, ``vf_coef`` and ``max_grad_norm`` play no part in this update.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **PPO.policy_aliases,
        "MlpPolicy": PaperActorCriticPolicy,
    }

    def __init__(
        self,
        policy: str | type[PaperActorCriticPolicy],
        env: Any,
        *args: Any,
        vf_learning_rate: float = 1e-3,
        vf_n_epochs: int = 80,
        **kwargs: Any,
    ) -> None:
        self.vf_learning_rate = vf_learning_rate
        self.vf_n_epochs = vf_n_epochs
        kwargs.setdefault("rollout_buffer_class", RewardToGoRolloutBuffer)
        kwargs.setdefault("batch_size", kwargs.get("n_steps", 2048))
        super().__init__(policy, env, *args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        policy = self.policy
        assert isinstance(policy, PaperActorCriticPolicy), "PaperPPO needs a PaperActorCriticPolicy"
        policy.optimizer = policy.optimizer_class(
            policy.actor_parameters(), lr=self.lr_schedule(1), **policy.optimizer_kwargs
        )
        self.critic_optimizer = policy.optimizer_class(
            policy.critic_parameters(), lr=self.vf_learning_rate, **policy.optimizer_kwargs
        )

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "critic_optimizer"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer", "critic_optimizer"], []

    def _actor_step(
        self,
        obs: th.Tensor,
        actions: th.Tensor,
        advantages: th.Tensor,
        old_log_prob: th.Tensor,
        clip_range: float,
    ) -> tuple[float, float]:
        """One actor iteration; returns its loss and the approx KL after the step."""
        ratio = th.exp(self.policy.get_distribution(obs).log_prob(actions) - old_log_prob)
        clipped = th.clamp(ratio, 1 - clip_range, 1 + clip_range)
        loss = -th.min(ratio * advantages, clipped * advantages).mean()
        self.policy.optimizer.zero_grad()
        loss.backward()
        self.policy.optimizer.step()
        with th.no_grad():
            approx_kl = (old_log_prob - self.policy.get_distribution(obs).log_prob(actions)).mean()
        return loss.item(), approx_kl.item()

    def _critic_step(self, obs: th.Tensor, returns: th.Tensor) -> float:
        loss = F.mse_loss(self.policy.predict_values(obs).flatten(), returns)
        self.critic_optimizer.zero_grad()
        loss.backward()
        self.critic_optimizer.step()
        return loss.item()

    def train(self) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        data = next(self.rollout_buffer.get(batch_size=None))
        actions = (
            data.actions.long().flatten() if isinstance(self.action_space, spaces.Discrete) else data.actions
        )
        advantages = data.advantages
        if self.normalize_advantage:
            advantages = (advantages - advantages.mean()) / (advantages.std(correction=0) + 1e-8)

        policy_losses, approx_kl = [], 0.0
        for _ in range(self.n_epochs):
            loss, approx_kl = self._actor_step(
                data.observations, actions, advantages, data.old_log_prob, clip_range
            )
            policy_losses.append(loss)
            if self.target_kl is not None and approx_kl > 1.5 * self.target_kl:
                break
        value_losses = [self._critic_step(data.observations, data.returns) for _ in range(self.vf_n_epochs)]

        self._n_updates += 1
        self.logger.record("train/policy_gradient_loss", float(np.mean(policy_losses)))
        self.logger.record("train/value_loss", float(np.mean(value_losses)))
        self.logger.record("train/approx_kl", approx_kl)
        self.logger.record("train/actor_iterations", len(policy_losses))
        self.logger.record("train/critic_iterations", len(value_losses))
        self.logger.record("train/clip_range", clip_range)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
