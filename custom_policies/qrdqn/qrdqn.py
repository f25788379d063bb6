"""sb3-contrib's QR-DQN with its quantile network's gradient written out, bit for bit.

sb3-contrib's ``QRDQN.train`` runs each gradient step through autograd: the quantile network's
forward passes of s and s' as module calls, the quantile Huber loss, and autograd's backward over
both. For the zoo's 4-256-256-2 network at batch 64 the graph and engine cost about as much as the
arithmetic. :class:`LeanQRDQN` computes the same step with the calls autograd itself makes: the
network's forward passes with F.linear's own ``addmm`` (:func:`~custom_policies.dqn.policies.dense_values`),
the loss and its gradient with respect to the quantiles as sb3-contrib's ``quantile_huber_loss`` and
autograd's backward of it compute them (:mod:`custom_policies.qrdqn.losses`), and the network's
backward written out
(:func:`~custom_policies.speed.dense.dense_backward`, autograd's kernels in autograd's order). The weights
after training are sb3-contrib's bit for bit (tested); a network this does not cover (another
extractor or activation, a subclass) takes sb3-contrib's own ``train``.

Gain of the written-out step over sb3-contrib's autograd one: 1.29 on qrdqn-zoo's training (the
table in :mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=written``.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import QRDQN
from stable_baselines3.common.policies import BasePolicy
from torch import nn

from custom_policies import speed
from custom_policies.dqn.buffers import lean_buffer_class
from custom_policies.dqn.policies import dense_values
from custom_policies.qrdqn.losses import quantile_huber_loss_and_grad
from custom_policies.qrdqn.policies import LeanQRDQNPolicy
from custom_policies.speed.dense import dense_backward
from custom_policies.speed.flat import clip_grad_norm, lean_step
from custom_policies.speed.flushing import FlushingQRDQN
from custom_policies.speed.greedy import quantile_layers


class LeanQRDQN(FlushingQRDQN):
    """sb3-contrib's QR-DQN (with :class:`~custom_policies.speed.lean.FlushesDenormals`) whose ``train``
    writes out the quantile network's forward and backward passes; the same weights bit for bit.

    Its ``MlpPolicy`` is :class:`~custom_policies.qrdqn.policies.LeanQRDQNPolicy`: sb3-contrib's,
    without the per-env-step mode switches and checks. Its parameters are QR-DQN's; nothing here is
    configurable, as nothing here changes a result.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **QRDQN.policy_aliases,
        "MlpPolicy": LeanQRDQNPolicy,
    }

    _layers: tuple[list[nn.Linear], list[nn.Linear]] | Literal[False] | None = False  # False: not decided

    def _setup_model(self) -> None:
        self.replay_buffer_class = lean_buffer_class(self)  # SB3's ReplayBuffer's samples, minus a copy
        super()._setup_model()

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_layers"]

    def _quantile_layers(self) -> tuple[list[nn.Linear], list[nn.Linear]] | None:
        """The online and the target network's layers, where both are plain dense ReLU networks."""
        if self._layers is False and not speed.enabled("written"):
            self._layers = None
        if self._layers is False:
            online, target = quantile_layers(self.quantile_net), quantile_layers(self.quantile_net_target)
            self._layers = (online, target) if online is not None and target is not None else None
        return self._layers

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """sb3-contrib's ``QRDQN.train``, each step's arithmetic unchanged (its lines are quoted)."""
        layers = self._quantile_layers()
        if layers is None:
            return super().train(gradient_steps, batch_size)
        online, target = layers
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        optimizer_step = lean_step(self.policy.optimizer)
        parameters = list(self.policy.parameters())  # once: clip_grad_norm reads their gradients
        assert isinstance(self.action_space, spaces.Discrete), "QR-DQN acts in a discrete space"
        shape = (-1, self.n_quantiles, int(self.action_space.n))  # QuantileNetwork.forward's view
        losses = []
        for _ in range(gradient_steps):
            assert self.replay_buffer is not None, "train() runs after _setup_model"
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
            with th.no_grad():
                next_quantiles = dense_values(target, replay_data.next_observations).view(shape)
                next_greedy_actions = next_quantiles.mean(dim=1, keepdim=True).argmax(dim=2, keepdim=True)
                next_greedy_actions = next_greedy_actions.expand(batch_size, self.n_quantiles, 1)
                next_quantiles = next_quantiles.gather(dim=2, index=next_greedy_actions).squeeze(dim=2)
                target_quantiles = replay_data.rewards + (1 - replay_data.dones) * discounts * next_quantiles
                inputs: list[th.Tensor] = []
                outputs = dense_values(online, replay_data.observations, inputs)
                current_quantiles = outputs.view(shape)
                actions = replay_data.actions[..., None].long().expand(batch_size, self.n_quantiles, 1)
                chosen = th.gather(current_quantiles, dim=2, index=actions).squeeze(dim=2)
                # sb3-contrib's quantile_huber_loss(chosen, target_quantiles, sum_over_quantiles=True)
                # and the gradient autograd's backward gives it, without autograd
                loss, chosen_grad = quantile_huber_loss_and_grad(chosen, target_quantiles)
                losses.append(loss.item())
                # GatherBackward0, then the network's backward as autograd's ViewBackward0 and
                # AddmmBackward0s run it, in place
                grad = th.zeros_like(current_quantiles).scatter_add_(2, actions, chosen_grad.unsqueeze(2))
                dense_backward(online, grad.view(len(outputs), -1), inputs, "relu")
            if self.max_grad_norm is not None:
                clip_grad_norm(parameters, self.max_grad_norm)
            optimizer_step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))
