"""The gradient of a dense ReLU Q-network's loss, written out: autograd's kernels without its engine.

For the paper's 4-512-256-64-2 network at batch 32 a gradient step is a few dozen small kernels;
autograd's graph building and engine cost about as much as the matrix products. Here the forward
pass of the batch of s keeps each layer's input, the loss's gradient is autograd's own formula
(``mse_loss_backward`` and the like), and :func:`~custom_policies.speed.dense.dense_backward` runs the
network's backward, so the gradients are autograd's bit for bit (tested on every loss and target
mode). Anything this does not cover (dueling heads, other activations, SB3's own Q-network) goes
through autograd.

A features extractor (the paper's CNN) before such a head runs through autograd, and only the head
is written out. For the paper's 134M-weight first dense layer that is what matters: autograd's
backward of the head over s and s' in one batch multiplies the s' rows' zero gradients too (twice
the work of the two largest products), and accumulates the 536 MB weight gradient into a zeroed
buffer (two more passes over it); here the products take the rows of s only and the gradient is
written in place, once.

Gain over autograd: 1.27 on ddqn-initial's training, 1.17 on dqn-zoo's, 2.65 on the paper CNN's
head (the table in :mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=written``.
"""

from __future__ import annotations

import torch as th
from torch import nn

from custom_policies.dqn.losses import keras_accuracy, loss_and_grad, next_state_values, td_targets
from custom_policies.dqn.policies import PaperQNetwork, dense_values
from custom_policies.speed.dense import dense_backward


class DenseGradient:
    """Q(s, .) and the gradients of a loss of it, for a network :func:`dense_layers` accepts.

    :param layers: the network's Linear layers, input to output.
    :param target_layers: the target network's (the same list where the target is the network).
    :param trunks: the online and the target network, where a features extractor comes before the
        layers (``dense_layers(q_net, head=True)``): their ``extract_features`` makes the layers'
        input, and the online one's backward is autograd's. None where the layers take the
        observations.
    """

    def __init__(
        self,
        layers: list[nn.Linear],
        target_layers: list[nn.Linear],
        trunks: tuple[PaperQNetwork, PaperQNetwork] | None = None,
    ) -> None:
        self.layers = layers
        self.target_layers = target_layers
        self.trunks = trunks
        self._features: th.Tensor | None = None  # the extractor's output for s, with its graph

    def _extract(self, network: int, obs: th.Tensor) -> th.Tensor:
        if self.trunks is None:
            return obs
        trunk = self.trunks[network]
        return trunk.extract_features(obs, trunk.features_extractor)

    def forward(self, obs: th.Tensor, next_obs: th.Tensor | None = None) -> tuple[th.Tensor, list[th.Tensor]]:
        """Q(s, .) without a graph for the layers, and the input of each layer (what its backward needs).

        :param next_obs: s', whose Q-values then follow those of s as further rows of one pass (one
            call per layer); without gradient.
        """
        if self.trunks is None:
            rows = obs
        else:
            with th.enable_grad():
                self._features = self._extract(0, obs)
            rows = self._features.detach()
        if next_obs is not None:
            rows = th.cat((rows, self._extract(0, next_obs)))
        inputs: list[th.Tensor] = []
        return dense_values(self.layers, rows, inputs), inputs

    def target_values(self, next_obs: th.Tensor) -> th.Tensor:
        """The target network's Q(s', .), without gradient."""
        return dense_values(self.target_layers, self._extract(1, next_obs))

    def backward(self, grad: th.Tensor, inputs: list[th.Tensor]) -> None:
        """Write each parameter's gradient of the loss whose gradient with respect to Q is ``grad``
        (:func:`~custom_policies.speed.dense.dense_backward`; ``grad`` may cover the first rows only), the
        features extractor's by autograd from the gradient of its output."""
        features, self._features = self._features, None
        grad_features = dense_backward(self.layers, grad, inputs, "relu", input_grad=features is not None)
        if features is None or grad_features is None or self.trunks is None:
            return
        grads = [p.grad for p in self.trunks[0].features_extractor.parameters() if p.grad is not None]
        if grads:
            th._foreach_zero_(grads)  # in place: they may be views of a flat optimizer's buffer
        features.backward(grad_features)

    def step(
        self,
        mode: str,
        loss_name: str,
        obs: th.Tensor,
        next_obs: th.Tensor,
        actions: th.Tensor,
        rewards: th.Tensor,
        dones: th.Tensor,
        discounts: th.Tensor | float,
    ) -> tuple[th.Tensor, th.Tensor]:
        """PaperDQN's loss and accuracy for target ``mode`` and loss ``loss_name``, with the gradients
        written (autograd's, bit for bit): the dense layers without autograd, a features extractor
        before them through it. In ``target`` mode s' goes through the target network only; else s
        and s' take one pass of the online network (one call per layer, the same rows)."""
        with th.no_grad():
            if mode == "target":
                q_values, inputs = self.forward(obs)
                next_online = None
            else:
                both, inputs = self.forward(obs, next_obs)
                q_values, next_online = both[: len(obs)], both[len(obs) :]
            next_values = next_state_values(mode, next_online, lambda: self.target_values(next_obs))
            actions = actions.long()
            targets = td_targets(rewards, dones, discounts, next_values)
            loss, grad, target_vector = loss_and_grad(loss_name, q_values, actions, targets)
            accuracy = keras_accuracy(q_values, actions, targets, target_vector)
            self.backward(grad, inputs)
        return loss, accuracy
