"""SB3's PPO with its update's gradients written out, bit for bit (method ``sb3-ppo``).

SB3's ``PPO.train`` builds an autograd graph over both networks at every mini-batch, through some
twenty module calls and a distribution object, and runs autograd's engine over it. For the 64-64 tanh
actor and critic the graph and engine cost more than the arithmetic. :class:`LeanPPO` computes the
same update with the calls autograd itself makes: each network's forward pass without module dispatch
(:class:`~custom_policies.ppo.policies.LeanActorCritic`), the clipped objective's and the value loss's
gradients by autograd's own backward formulas, and the networks' backward written out
(:func:`~custom_policies.speed.dense.dense_backward`). The weights after training are SB3's bit for bit
(tested against SB3's own ``PPO``); anything this does not cover takes SB3's own ``train``.

Gain over SB3's PPO.train: 1.26 on ppo-zoo's training (the table in :mod:`custom_policies.speed`);
off: ``HARNESS_SPEED_OFF=written``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.utils import explained_variance

from custom_policies import speed
from custom_policies.ppo.policies import ActorPass, LeanActorCritic, PaperActorCriticPolicy
from custom_policies.speed.flat import clip_grad_norm, lean_step
from custom_policies.speed.lean import RefusesNanRollouts


def categorical_entropy(actor: ActorPass) -> th.Tensor:
    """``Categorical(logits=raw).entropy()`` of ``actor``'s logits, torch's arithmetic, no graph."""
    logits = actor.raw - actor.lse  # Categorical(logits=raw): normalised
    probs = F.softmax(logits, dim=-1)  # Categorical.probs
    return -(th.clamp(logits, min=th.finfo(logits.dtype).min) * probs).sum(-1)


class LeanPPO(RefusesNanRollouts, PPO):
    """SB3's PPO whose ``train`` writes out both networks' gradients; the same weights bit for bit.

    Its ``MlpPolicy`` is :class:`~custom_policies.ppo.policies.PaperActorCriticPolicy`, whose default
    init is SB3's own: SB3's ``ActorCriticPolicy`` with the lean forward at each env step (the same
    actions, values and log-probabilities) and without the per-step mode switches and checks. Its
    parameters are SB3's PPO's. The written-out update covers what the zoo and the paper's mapping
    use: discrete actions, a plain MLP actor and critic with one kind of activation each, no entropy
    bonus (``ent_coef`` 0: the entropy's gradient is then zero) and no value clipping; anything else
    (and a policy another class) runs SB3's own ``PPO.train``.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **PPO.policy_aliases,
        "MlpPolicy": PaperActorCriticPolicy,
    }

    def lean_update(self) -> LeanActorCritic | None:
        """The lean path ``train`` takes, or None where it runs SB3's own."""
        policy = self.policy
        if not isinstance(policy, PaperActorCriticPolicy) or not isinstance(
            self.action_space, spaces.Discrete
        ):
            return None
        if self.ent_coef != 0 or self.clip_range_vf is not None or not speed.enabled("written"):
            return None
        lean = policy.lean()
        if lean is None or lean.actor_activation is None or lean.critic_activation is None:
            return None
        return lean

    def train(self) -> None:
        """SB3's ``PPO.train``: the same mini-batches, losses, KL stop, gradient clipping, optimizer
        step and logs, each value computed as SB3 computes it, the gradients written out."""
        lean = self.lean_update()
        if lean is None:
            return super().train()
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        step = lean_step(self.policy.optimizer)
        parameters = list(self.policy.parameters())  # once: clip_grad_norm reads their gradients
        entropy_losses: list[float] = []
        pg_losses: list[float] = []
        value_losses: list[float] = []
        clip_fractions: list[float] = []
        continue_training = True
        for _ in range(self.n_epochs):
            approx_kl_divs: list[np.ndarray] = []
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                obs, old_log_prob = rollout_data.observations, rollout_data.old_log_prob
                actor = lean.actor_pass(obs, rollout_data.actions.long().flatten())
                advantages = rollout_data.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                # -L_CLIP, SB3's policy_loss, its gradient written into the actor's .grad
                policy_loss = lean.clip_loss_and_grad(actor, old_log_prob, advantages, clip_range)
                pg_losses.append(policy_loss.item())
                log_ratio = actor.log_prob - old_log_prob
                ratio = th.exp(log_ratio)
                clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())
                # F.mse_loss(returns, values), its gradient (of vf_coef * value_loss) into the critic's
                value_loss = lean.value_loss_and_grad(obs, rollout_data.returns, self.vf_coef)
                value_losses.append(value_loss.item())
                entropy_loss = -th.mean(categorical_entropy(actor))
                entropy_losses.append(entropy_loss.item())
                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                approx_kl_divs.append(approx_kl_div)
                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    break
                # SB3's zero_grad() and loss.backward(): every parameter's .grad was just overwritten
                clip_grad_norm(parameters, self.max_grad_norm)
                step()
            self._n_updates += 1
            if not continue_training:
                break

        buffer = self.rollout_buffer
        explained_var = explained_variance(buffer.values.flatten(), buffer.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
