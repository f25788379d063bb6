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

from custom_policies import speed
from custom_policies.ppo.buffers import RewardToGoRolloutBuffer
from custom_policies.ppo.policies import ActorPass, PaperActorCriticPolicy, clip_terms
from custom_policies.speed.flat import lean_step
from custom_policies.speed.lean import RefusesNanRollouts
from custom_policies.speed.optimizers import flat_counterpart


class PaperPPO(RefusesNanRollouts, PPO):
    """SB3's PPO with the paper's update: separate actor and critic steps, each with its own Adam.

    Per rollout ("epoch" in the paper): up to ``n_epochs`` full-batch actor iterations on -L_CLIP
    (no entropy bonus), stopping once approx KL(old, new) > 1.5 * target_kl, measured after the step
    as the reference code does; then always ``vf_n_epochs`` full-batch critic iterations on the MSE
    to the reward-to-go. ``learning_rate`` is the actor's, ``vf_learning_rate`` the critic's.
    ``ent_coef``, ``vf_coef`` and ``max_grad_norm`` play no part in this update.

    :param batch_size: None (the default): the whole rollout, which is what the update uses; SB3's
        mini-batch size is otherwise unused here.
    :param vf_learning_rate: the critic's Adam learning rate.
    :param vf_n_epochs: full-batch critic iterations per rollout.
    :param rollout_buffer_class: :class:`RewardToGoRolloutBuffer`, the paper's value targets.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **PPO.policy_aliases,
        "MlpPolicy": PaperActorCriticPolicy,
    }

    def __init__(
        self,
        policy: str | type[PaperActorCriticPolicy],
        env: Any,
        *,
        n_steps: int = 2048,
        batch_size: int | None = None,
        vf_learning_rate: float = 1e-3,
        vf_n_epochs: int = 80,
        rollout_buffer_class: type[RolloutBuffer] | None = RewardToGoRolloutBuffer,
        **kwargs: Any,
    ) -> None:
        self.vf_learning_rate = vf_learning_rate
        self.vf_n_epochs = vf_n_epochs
        super().__init__(
            policy,
            env,
            n_steps=n_steps,
            batch_size=n_steps if batch_size is None else batch_size,
            rollout_buffer_class=rollout_buffer_class,
            **kwargs,
        )

    def _setup_model(self) -> None:
        # The flat optimizer from the start (as PaperDQN): SB3's policy builds one over every
        # parameter, which the actor's and critic's own replace below.
        self.policy_kwargs["optimizer_class"] = flat_counterpart(
            self.policy_kwargs.get("optimizer_class", th.optim.Adam)
        )
        super()._setup_model()
        policy = self.policy
        assert isinstance(policy, PaperActorCriticPolicy), "PaperPPO needs a PaperActorCriticPolicy"
        # SB3 types optimizer_class as type[Optimizer], whose base __init__ takes no lr; every
        # concrete optimizer does (SB3's own policies ignore the same call).
        policy.optimizer = policy.optimizer_class(
            policy.actor_parameters(),
            lr=self.lr_schedule(1),  # type: ignore[call-arg]
            **policy.optimizer_kwargs,
        )
        self.critic_optimizer = policy.optimizer_class(
            policy.critic_parameters(),
            lr=self.vf_learning_rate,  # type: ignore[call-arg]
            **policy.optimizer_kwargs,
        )

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "critic_optimizer"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer", "critic_optimizer"], []

    def _actor_loss(
        self, log_prob: th.Tensor, advantages: th.Tensor, old_log_prob: th.Tensor, clip_range: float
    ) -> th.Tensor:
        """-L_CLIP of the current log-probabilities."""
        _, unclipped, clipped = clip_terms(log_prob, old_log_prob, advantages, clip_range)
        return -th.min(unclipped, clipped).mean()

    def train(self) -> None:
        """The paper's update, with each network evaluation done once.

        Results are those of the reference order (all actor iterations, then all critic
        iterations), bit for bit, because the two networks share no parameter and the advantages
        are fixed: iteration i steps the actor (while it runs) and the critic together, from one
        backward pass of the sum of their losses (each parameter's gradient comes from its own
        loss alone). The log-probabilities computed after an actor step give both that step's
        approx KL and the next iteration's loss, so the actor network runs once per iteration.
        On the lean path (:meth:`PaperActorCriticPolicy.lean`) both networks' gradients are written
        out (``LeanActorCritic.clip_loss_and_grad`` and ``value_loss_and_grad``: autograd's
        formulas and kernels, the same bits, tested) and no autograd graph is built.
        """
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        schedule = self.clip_range
        assert callable(schedule), "SB3's _setup_model makes clip_range a schedule"
        clip_range = schedule(self._current_progress_remaining)
        data = next(self.rollout_buffer.get(batch_size=None))
        obs, old_log_prob = data.observations, data.old_log_prob
        actions = (
            data.actions.long().flatten() if isinstance(self.action_space, spaces.Discrete) else data.actions
        )
        advantages = data.advantages
        if self.normalize_advantage:
            advantages = (advantages - advantages.mean()) / (advantages.std(correction=0) + 1e-8)

        # Gradients are zeroed in place, not dropped, so they stay the views of FlatAdam's buffers
        # (0 + g is g; the updates are the same bits).
        actor_step, critic_step = lean_step(self.policy.optimizer), lean_step(self.critic_optimizer)
        policy_losses: list[float] = []
        value_losses: list[float] = []
        approx_kl, actor_runs = 0.0, self.n_epochs > 0
        policy = self.policy
        assert isinstance(policy, PaperActorCriticPolicy), "checked in _setup_model"
        lean = policy.lean() if isinstance(self.action_space, spaces.Discrete) else None
        # The lean path where each network's backward is written out (one kind of activation).
        written = lean if speed.enabled("written") else None
        actor_lean = written if written is not None and written.actor_activation is not None else None
        critic_lean = written if written is not None and written.critic_activation is not None else None

        def actor_forward() -> tuple[th.Tensor, ActorPass | None]:
            """The log-probabilities of the taken actions (with a graph, unless the actor's backward
            is written out: then with what that needs)."""
            if actor_lean is not None:
                actor = actor_lean.actor_pass(obs, actions)
                return actor.log_prob, actor
            if lean is not None:  # the same calls without module dispatch
                return lean.log_prob(obs, actions), None
            return policy.get_distribution(obs).log_prob(actions), None

        def critic_values() -> th.Tensor:
            return (lean.values(obs) if lean is not None else policy.predict_values(obs)).flatten()

        log_prob, actor_pass = actor_forward()
        for iteration in range(max(self.n_epochs, self.vf_n_epochs)):
            actor_runs = actor_runs and iteration < self.n_epochs
            critic_runs = iteration < self.vf_n_epochs
            if not (actor_runs or critic_runs):
                break
            graphed: list[th.Tensor] = []  # the losses autograd differentiates (one backward pass)
            if actor_runs and actor_lean is not None and actor_pass is not None:  # gradients written out
                actor_loss = actor_lean.clip_loss_and_grad(actor_pass, old_log_prob, advantages, clip_range)
            elif actor_runs:
                actor_loss = self._actor_loss(log_prob, advantages, old_log_prob, clip_range)
                self.policy.optimizer.zero_grad(set_to_none=False)
                graphed.append(actor_loss)
            if critic_runs and critic_lean is not None:  # gradients written out
                value_loss = critic_lean.value_loss_and_grad(obs, data.returns)
            elif critic_runs:
                value_loss = F.mse_loss(critic_values(), data.returns)
                self.critic_optimizer.zero_grad(set_to_none=False)
                graphed.append(value_loss)
            if graphed:
                sum(graphed[1:], graphed[0]).backward()
            if actor_runs:
                actor_step()
                policy_losses.append(actor_loss.item())
                log_prob, actor_pass = actor_forward()  # after the step
                approx_kl = (old_log_prob - log_prob.detach()).mean().item()
                if self.target_kl is not None and approx_kl > 1.5 * self.target_kl:
                    actor_runs = False
            if critic_runs:
                critic_step()
                value_losses.append(value_loss.item())

        self._n_updates += 1
        self.logger.record("train/policy_gradient_loss", float(np.mean(policy_losses)))
        self.logger.record("train/value_loss", float(np.mean(value_losses)))
        self.logger.record("train/approx_kl", approx_kl)
        self.logger.record("train/actor_iterations", len(policy_losses))
        self.logger.record("train/critic_iterations", len(value_losses))
        self.logger.record("train/clip_range", clip_range)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
