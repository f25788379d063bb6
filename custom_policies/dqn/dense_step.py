"""The gradient of a dense ReLU Q-network's loss, written out: autograd's kernels without its engine.

For the paper's 4-512-256-64-2 network at batch 32 a gradient step is a few dozen small kernels;
autograd's graph building and engine cost about as much as the matrix products. Here the forward
pass of the batch of s keeps each layer's input, the loss's gradient is autograd's own formula
(``mse_loss_backward`` and the like), and :func:`~custom_policies.dense.dense_backward` runs the
network's backward, so the gradients are autograd's bit for bit (tested on every loss and target
mode). Anything this does not cover (dueling heads, other activations, convolutions, SB3's own
Q-network) goes through autograd.
"""

from __future__ import annotations

import torch as th
from torch import nn

from custom_policies.dense import dense_backward
from custom_policies.dqn.policies import dense_values


class DenseGradient:
    """Q(s, .) and the gradients of a loss of it, for a network :func:`dense_layers` accepts.

    :param layers: the network's Linear layers, input to output.
    :param target_layers: the target network's (the same list where the target is the network).
    """

    def __init__(self, layers: list[nn.Linear], target_layers: list[nn.Linear]) -> None:
        self.layers = layers
        self.target_layers = target_layers

    def forward(self, obs: th.Tensor) -> tuple[th.Tensor, list[th.Tensor]]:
        """Q(s, .) without a graph, and the input of each layer (what its backward needs)."""
        inputs: list[th.Tensor] = []
        return dense_values(self.layers, obs, inputs), inputs

    def backward(self, grad: th.Tensor, inputs: list[th.Tensor]) -> None:
        """Write each parameter's gradient of the loss whose gradient with respect to Q is ``grad``
        (:func:`~custom_policies.dense.dense_backward`; ``grad`` may cover the first rows only)."""
        dense_backward(self.layers, grad, inputs, "relu")
