"""The backward pass of a dense network, written out: autograd's kernels without its engine.

For the paper's small networks a gradient step is a few dozen small kernels, and autograd's graph
building and engine cost about as much as the matrix products. :func:`dense_backward` calls the
kernels autograd's own backward formulas call (the addmm backward's two products and bias sum, then
``threshold_backward`` for ReLU or ``tanh_backward`` for tanh, both on the activation's output), in
the same order and with the same operand layouts, so the gradients are autograd's bit for bit
(tested for the DQN family's ReLU networks and the PPO critic's tanh one).

Part of the written-out gradients (gain 1.12-1.29 over autograd on the rows' training, 2.65 on the
paper CNN's head; the table in :mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=written``.
"""

from __future__ import annotations

from collections.abc import Callable

import torch as th
from torch import nn

from custom_policies.speed.flat import ALIGNMENT

ACTIVATION_BACKWARD: dict[str, Callable[[th.Tensor, th.Tensor], th.Tensor]] = {
    "relu": lambda grad, out: th.ops.aten.threshold_backward(grad, out, 0),  # ReluBackward0
    "tanh": th.ops.aten.tanh_backward,  # TanhBackward0
}


def dense_backward(
    layers: list[nn.Linear],
    grad: th.Tensor,
    inputs: list[th.Tensor],
    activation: str,
    input_grad: bool = False,
) -> th.Tensor | None:
    """Write each parameter's gradient of the loss whose gradient with respect to the network's
    output is ``grad``, for ``layers`` (Linear, activation, ..., Linear) whose forward pass saw
    ``inputs`` (each layer's input: the observations, then each activation's output).

    ``grad`` may cover the first rows of that batch (DQN's batch of s, where s' went through the
    same pass): only those rows' inputs enter the products. Each gradient is written into the
    parameter's ``.grad`` in place (``out=``), with no temporary and no copy, so it stays a view of
    a flat optimizer's buffer (one not aligned as a fresh tensor is gets the product computed fresh
    and copied in: MKL rounds otherwise into it, :data:`~custom_policies.speed.flat.ALIGNMENT`); the
    weight's as ``grad.t().mm(input)``, which is autograd's
    ``(input.t().mm(grad)).t()`` bit for bit (the same sums over the batch, tested), laid out as
    the weight is.

    :param activation: ``relu`` or ``tanh``, the activation between the layers.
    :param input_grad: also return the gradient with respect to the first layer's input (the
        features a convolutional trunk made, whose own backward autograd then runs), for the
        first rows only, as ``grad.mm(weight)``: what autograd's AddmmBackward0 computes, without
        the products for rows whose gradient is zero.
    :return: that input gradient, or None.
    """
    backward = ACTIVATION_BACKWARD[activation]
    rows = len(grad)
    for index in range(len(layers) - 1, -1, -1):
        layer = layers[index]
        weight, bias = layer.weight, layer.bias  # one module attribute lookup each
        layer_input = inputs[index][:rows]
        if weight.grad is None:
            weight.grad = th.empty_like(weight)
        if bias.grad is None:
            bias.grad = th.empty_like(bias)
        if weight.grad.data_ptr() % ALIGNMENT == 0 and bias.grad.data_ptr() % ALIGNMENT == 0:
            th.mm(grad.t(), layer_input, out=weight.grad)  # AddmmBackward0: mat1.t().mm(grad), .t()
            th.sum(grad, 0, out=bias.grad)
        else:  # the bits of a fresh (aligned) output, as autograd's
            weight.grad.copy_(th.mm(grad.t(), layer_input))
            bias.grad.copy_(th.sum(grad, 0))
        if index > 0 or input_grad:
            grad = grad.mm(weight)  # AddmmBackward0: grad.mm(mat2.t()), mat2 = weight.t()
        if index > 0:
            grad = backward(grad, layer_input)
    return grad if input_grad else None
