"""The gradient of a dense ReLU Q-network's loss, written out: autograd's kernels without its engine.

For the paper's 4-512-256-64-2 network at batch 32 a gradient step is a few dozen small kernels;
autograd's graph building and engine cost about as much as the matrix products. Here the forward
pass of the batch of s keeps each layer's output, and the backward pass calls the kernels autograd's
own backward formulas call (``mse_loss_backward``, the addmm backward's two products and bias sum,
``threshold_backward`` for ReLU), in the same order and with the same operand layouts, so the
gradients are autograd's bit for bit (tested on every loss and target mode). Anything this does not
cover (dueling heads, other activations, convolutions, SB3's own Q-network) goes through autograd.
"""

from __future__ import annotations

import torch as th
import torch.nn.functional as F
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from custom_policies.dqn.policies import DuelingQNetwork, PaperQNetwork


def dense_layers(q_net: nn.Module) -> list[nn.Linear] | None:
    """The Linear layers of a plain dense ReLU Q-network (Linear, ReLU, ..., Linear), or None."""
    if type(q_net) is not PaperQNetwork or isinstance(q_net, DuelingQNetwork):
        return None
    if not isinstance(q_net.features_extractor, FlattenExtractor) or q_net.features_dtype is not None:
        return None
    modules = list(q_net.q_net)
    linears = modules[0::2]
    if not linears or not all(type(m) is nn.Linear and m.bias is not None for m in linears):
        return None
    if not all(type(m) is nn.ReLU for m in modules[1::2]) or len(modules) != 2 * len(linears) - 1:
        return None
    return linears  # type: ignore[return-value]  # each checked to be nn.Linear above


class DenseGradient:
    """Q(s, .) and the gradients of a loss of it, for a network :func:`dense_layers` accepts.

    :param layers: the network's Linear layers, input to output.
    """

    def __init__(self, layers: list[nn.Linear]) -> None:
        self.layers = layers

    def forward(self, obs: th.Tensor) -> tuple[th.Tensor, list[th.Tensor]]:
        """Q(s, .) without a graph, and the input of each layer (what its backward needs)."""
        inputs = [obs.float().flatten(1)]
        out = inputs[0]
        for index, layer in enumerate(self.layers):
            out = th.addmm(layer.bias, out, layer.weight.t())  # F.linear's own call for 2-D input
            if index < len(self.layers) - 1:
                out = th.relu(out)
                inputs.append(out)
        return out, inputs

    def backward(self, grad: th.Tensor, inputs: list[th.Tensor]) -> None:
        """Write each parameter's gradient of the loss whose gradient with respect to Q is ``grad``."""
        for index in range(len(self.layers) - 1, -1, -1):
            layer = self.layers[index]
            weight_grad = inputs[index].t().mm(grad).t()  # AddmmBackward0: mat1.t().mm(grad), then TBackward
            bias_grad = grad.sum(0)
            if index > 0:
                grad = grad.mm(layer.weight)  # AddmmBackward0: grad.mm(mat2.t()), mat2 = weight.t()
                grad = th.ops.aten.threshold_backward(grad, inputs[index], 0)  # ReLU's backward
            for param, value in ((layer.weight, weight_grad), (layer.bias, bias_grad)):
                if param.grad is None:
                    param.grad = value.contiguous()
                else:
                    param.grad.copy_(value)  # 0 + g == g: what accumulating into zeroed grads gives


def loss_and_grad(
    loss_name: str, q_values: th.Tensor, actions: th.Tensor, targets: th.Tensor
) -> tuple[th.Tensor, th.Tensor]:
    """The loss (for logging) and its gradient with respect to Q(s, .), as autograd computes it.

    :param loss_name: ``keras_mse``, ``mse`` or ``huber`` (PaperDQN's losses).
    :param q_values: Q(s, .), shape (batch, actions).
    :param actions: taken actions, (batch, 1), int64.
    :param targets: TD targets, (batch, 1).
    """
    if loss_name == "keras_mse":
        target_vector = q_values.scatter(1, actions, targets)
        loss = F.mse_loss(q_values, target_vector)
        return loss, th.ops.aten.mse_loss_backward(th.ones_like(loss), q_values, target_vector, 1)
    chosen = q_values.gather(1, actions)
    if loss_name == "mse":
        loss = F.mse_loss(chosen, targets)
        chosen_grad = th.ops.aten.mse_loss_backward(th.ones_like(loss), chosen, targets, 1)
    else:
        loss = F.smooth_l1_loss(chosen, targets)
        chosen_grad = th.ops.aten.smooth_l1_loss_backward(th.ones_like(loss), chosen, targets, 1, 1.0)
    return loss, th.zeros_like(q_values).scatter_add(1, actions, chosen_grad)  # GatherBackward0
