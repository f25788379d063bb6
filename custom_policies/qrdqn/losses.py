"""sb3-contrib's quantile Huber loss and its gradient, as autograd computes them, without autograd.

QR-DQN's loss compares each of the batch's chosen quantiles with each target quantile: for the zoo's
10 quantiles at batch 64, a few dozen element-wise kernels on 64 x 10 x 10 tensors. Through autograd
(the loss built as a graph, then ``backward``) those kernels cost less than the graph and the engine
around them: about 0.4 ms a gradient step on this project's CPUs, a fifth of qrdqn-zoo's step.
:func:`quantile_huber_loss_and_grad` runs the forward pass as ``sb3_contrib.common.utils.
quantile_huber_loss`` writes it and then the backward formulas autograd applies to it, node by node
(``derivatives.yaml``), so both the loss and the gradient are the same bits (tested against
sb3-contrib's loss and ``backward``): 0.15 ms against 0.41 ms a call here, one thread.
"""

from __future__ import annotations

import functools

import torch as th


@functools.cache
def midpoints(n_quantiles: int, device: th.device) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """sb3-contrib's cumulative probabilities tau = (i + 0.5) / n, shaped (1, n, 1) for QR-DQN; the
    weight |tau - 1| its loss gives a negative difference, as that expression rounds; and a float32
    1, which divided by the element count gives MeanBackward0's gradient as float32 rounds it."""
    cum_prob = ((th.arange(n_quantiles, device=device, dtype=th.float) + 0.5) / n_quantiles).view(1, -1, 1)
    return cum_prob, th.abs(cum_prob - 1.0), th.ones((), device=device)


@th.no_grad()
def quantile_huber_loss_and_grad(
    current_quantiles: th.Tensor, target_quantiles: th.Tensor
) -> tuple[th.Tensor, th.Tensor]:
    """``quantile_huber_loss(current_quantiles, target_quantiles, sum_over_quantiles=True)`` for
    QR-DQN's (batch, n_quantiles) shapes, and its gradient with respect to ``current_quantiles``.

    The forward pass is sb3-contrib's, with exact operations in fewer kernels: the weight
    |tau - 1[delta < 0]| picked per element from its two values. The backward pass gives each element
    the value autograd's nodes give it (MeanBackward0: g = 1 / n; SumBackward1, MulBackward0: g * w;
    WhereBackward0 into AbsBackward0: g * w * sgn(delta), exactly +-g * w, where |delta| > 1, and
    into MulBackward1 and PowBackward0: (g * w * 0.5) * (2 * delta), which is g * w * delta rounded
    once, as halving and doubling are exact; SubBackward0's negated sum over the target quantiles,
    a negation commuting with rounding). Zeros may differ in sign only, which the caller's
    scatter into a zero gradient erases. Tested bit for bit against sb3-contrib's loss and backward.

    :param current_quantiles: the chosen action's quantiles, (batch, n_quantiles).
    :param target_quantiles: the target quantiles, (batch, n_target_quantiles).
    :return: the loss (0-d) and d loss / d current_quantiles, (batch, n_quantiles).
    """
    cum_prob, below_weight, one = midpoints(current_quantiles.shape[-1], current_quantiles.device)
    pairwise_delta = target_quantiles.unsqueeze(-2) - current_quantiles.unsqueeze(-1)
    abs_pairwise_delta = th.abs(pairwise_delta)
    large = abs_pairwise_delta > 1
    huber_loss = th.where(large, abs_pairwise_delta - 0.5, pairwise_delta**2 * 0.5)
    weight = th.where(pairwise_delta < 0, below_weight, cum_prob)
    summed = (weight * huber_loss).sum(dim=-2)
    loss = summed.mean()
    grad = weight * (one / summed.numel())
    delta_grad = th.where(large, th.copysign(grad, pairwise_delta), grad * pairwise_delta)
    return loss, -delta_grad.sum(dim=-1)
