"""The DQN family's targets (the one place they are computed), losses and the paper's accuracy, and
each loss's gradient with respect to Q(s, .) as autograd computes it (what
:class:`~custom_policies.dqn.dense_step.DenseGradient` back-propagates)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal, get_args

import torch as th
import torch.nn.functional as F

Loss = Literal["keras_mse", "mse", "huber"]
LOSSES: tuple[str, ...] = get_args(Loss)
TargetMode = Literal["online", "target", "double"]
TARGET_MODES: tuple[str, ...] = get_args(TargetMode)


def next_state_values(
    mode: str, online_next: th.Tensor | None, target_next: Callable[[], th.Tensor]
) -> th.Tensor:
    """The value of s' each target mode bootstraps from: max_a Q'(s', a) (``target``), max_a Q(s', a)
    (``online``) or Q'(s', argmax_a Q(s', a)) (``double``).

    :param online_next: the online network's Q(s', .); None in ``target`` mode, which does not read it.
    :param target_next: computes the target network's Q'(s', .), called only where a mode reads it.
    """
    if mode == "target":
        return target_next().max(dim=1).values
    assert online_next is not None, f"target mode {mode!r} reads the online Q(s', .)"
    if mode == "online":
        return online_next.max(dim=1).values
    return target_next().gather(1, online_next.argmax(dim=1, keepdim=True)).squeeze(1)


def keras_accuracy(
    q_values: th.Tensor, actions: th.Tensor, targets: th.Tensor, target_vector: th.Tensor | None = None
) -> th.Tensor:
    """Keras's categorical accuracy of ``model.fit(state, target_vector)`` (SPEC.md: accuracy).

    The target vector is the prediction with the taken action's entry replaced by the TD target;
    a row counts when its argmax equals the prediction's argmax.

    :param q_values: predictions Q(s, .), shape (batch, actions).
    :param actions: taken actions, shape (batch, 1), int64.
    :param targets: TD targets for the taken actions, shape (batch, 1).
    :param target_vector: that target vector where the caller has it already (``loss_and_grad``'s).
    :return: the share of rows that agree, a 0-d tensor.
    """
    if target_vector is None:
        target_vector = q_values.detach().scatter(1, actions, targets)
    return (target_vector.argmax(dim=1) == q_values.argmax(dim=1)).float().mean()


def td_targets(
    rewards: th.Tensor, dones: th.Tensor, discounts: th.Tensor | float, next_values: th.Tensor
) -> th.Tensor:
    """Y = r + (1 - done) * gamma * next-state value, shape (batch, 1)."""
    return rewards + (1 - dones) * discounts * next_values.reshape(-1, 1)


def autograd_loss(loss_name: str, q_values: th.Tensor, actions: th.Tensor, targets: th.Tensor) -> th.Tensor:
    """The loss of Q(s, .) against the TD targets, with autograd's graph (``keras_mse``: the untaken
    actions' entries of the target vector equal the prediction, so their gradient is zero)."""
    if loss_name == "keras_mse":
        return F.mse_loss(q_values, q_values.detach().scatter(1, actions, targets))
    if loss_name == "mse":
        return F.mse_loss(q_values.gather(1, actions), targets)
    return F.smooth_l1_loss(q_values.gather(1, actions), targets)


def loss_and_grad(
    loss_name: str, q_values: th.Tensor, actions: th.Tensor, targets: th.Tensor
) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
    """The loss (for logging), its gradient with respect to Q(s, .), as autograd computes it, and
    for ``keras_mse`` the target vector it was taken against (what :func:`keras_accuracy` compares).

    :param loss_name: ``keras_mse``, ``mse`` or ``huber`` (PaperDQN's losses).
    :param q_values: Q(s, .), shape (batch, actions).
    :param actions: taken actions, (batch, 1), int64.
    :param targets: TD targets, (batch, 1).
    """
    if loss_name == "keras_mse":
        target_vector = q_values.scatter(1, actions, targets)
        loss = F.mse_loss(q_values, target_vector)
        grad = th.ops.aten.mse_loss_backward(th.ones_like(loss), q_values, target_vector, 1)
        return loss, grad, target_vector
    chosen = q_values.gather(1, actions)
    if loss_name == "mse":
        loss = F.mse_loss(chosen, targets)
        chosen_grad = th.ops.aten.mse_loss_backward(th.ones_like(loss), chosen, targets, 1)
    else:
        loss = F.smooth_l1_loss(chosen, targets)
        chosen_grad = th.ops.aten.smooth_l1_loss_backward(th.ones_like(loss), chosen, targets, 1, 1.0)
    return loss, th.zeros_like(q_values).scatter_add(1, actions, chosen_grad), None  # GatherBackward0
