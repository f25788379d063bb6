"""The paper's PPO policy: SB3's actor-critic with Keras init and separate actor/critic parameters."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from custom_policies import speed
from custom_policies.initializers import init_weights
from custom_policies.speed.dense import dense_backward
from custom_policies.speed.lean import SkipsRedundantModeSwitch, UncheckedCategoricalDistribution


class PaperActorCriticPolicy(SkipsRedundantModeSwitch, ActorCriticPolicy):
    """SB3's actor-critic policy with a named weight init (the paper's Keras PPO used glorot_uniform).

    Its mode switches and categorical distributions skip SB3's per-step walks and checks
    (:mod:`custom_policies.speed.lean`); the numbers are SB3's.
    """

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)
    _lean: LeanActorCritic | Literal[False] | None = False  # forward's plan; False: not decided yet

    def __init__(self, *args: Any, init: str = "sb3", **kwargs: Any) -> None:
        self.init = init
        if init != "sb3":
            kwargs["ortho_init"] = False
        super().__init__(*args, **kwargs)
        self.action_dist = UncheckedCategoricalDistribution.replacing(self.action_dist)
        for module in (self.mlp_extractor, self.action_net, self.value_net):
            init_weights(module, init)

    def lean(self) -> LeanActorCritic | None:
        """The module-free path (:class:`LeanActorCritic`) for a plain MLP actor-critic over a flat
        observation with discrete actions, or None; decided at the first call."""
        if self._lean is False:
            self._lean = LeanActorCritic.of(self)
        return self._lean

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """SB3's forward (what collect_rollouts calls at every env step), on :meth:`lean`'s path
        where there is one."""
        lean = self.lean()
        if lean is None:
            return super().forward(obs, deterministic)
        return lean(obs, deterministic)

    def actor_parameters(self) -> list[nn.Parameter]:
        """Parameters of the policy branch: features extractor, policy MLP and logits layer."""
        return [
            *self.pi_features_extractor.parameters(),
            *self.mlp_extractor.policy_net.parameters(),
            *self.action_net.parameters(),
        ]

    def critic_parameters(self) -> list[nn.Parameter]:
        """Parameters of the value branch: its MLP and the value layer."""
        shared = {id(p) for p in self.pi_features_extractor.parameters()}
        return [
            *(p for p in self.vf_features_extractor.parameters() if id(p) not in shared),
            *self.mlp_extractor.value_net.parameters(),
            *self.value_net.parameters(),
        ]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "init": self.init}


ACTIVATIONS = {nn.Tanh: th.tanh, nn.ReLU: th.relu}
ACTIVATION_NAMES = {th.tanh: "tanh", th.relu: "relu"}  # dense_backward's names


Layers = list[tuple[nn.Linear, Any]]  # (Linear, its activation function)


def _mlp(sequential: nn.Module) -> Layers | None:
    """(Linear, activation function) pairs of SB3's ``create_mlp`` output, or None."""
    modules = list(sequential.children())
    pairs = list(zip(modules[0::2], modules[1::2], strict=False))
    if len(modules) != 2 * len(pairs) or not all(type(m) is nn.Linear for m, _ in pairs):
        return None
    if not all(type(act) in ACTIVATIONS for _, act in pairs):
        return None
    return [(linear, ACTIVATIONS[type(act)]) for linear, act in pairs]  # type: ignore[misc]


def clip_terms(
    log_prob: th.Tensor, old_log_prob: th.Tensor, advantages: th.Tensor, clip_range: float
) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """PPO's probability ratio and the two terms of its clipped objective, ratio * A and
    clip(ratio, 1 - c, 1 + c) * A; -L_CLIP is ``-th.min(unclipped, clipped).mean()``."""
    ratio = th.exp(log_prob - old_log_prob)
    clipped = th.clamp(ratio, 1 - clip_range, 1 + clip_range)
    return ratio, ratio * advantages, clipped * advantages


def _one_kind(layers: Layers) -> str | None:
    kinds = {ACTIVATION_NAMES[activation] for _, activation in layers}
    return kinds.pop() if len(kinds) == 1 else None


@dataclass
class ActorPass:
    """A graph-free pass of the actor over a batch: the log-probabilities of the taken actions and
    what their written-out backward needs (each layer's input, the raw logits, their logsumexp)."""

    log_prob: th.Tensor
    inputs: list[th.Tensor]
    raw: th.Tensor
    lse: th.Tensor
    index: th.Tensor


class LeanActorCritic:
    """SB3's ``ActorCriticPolicy.forward`` for a plain MLP actor-critic, without module dispatch.

    The same calls, in the same order: ``obs.float()`` and a flatten (``preprocess_obs`` and
    ``FlattenExtractor`` of a Box observation), F.linear's ``addmm`` and the activations, then
    torch's ``Categorical(logits=...)`` arithmetic: logits normalised by their logsumexp, a softmax,
    one draw a row as ``multinomial`` makes it (the same random numbers and arithmetic), the
    log-probability gathered from the normalised logits. So actions, values and log-probabilities
    are SB3's bit for bit (tested), at a fraction of the cost of some twenty module calls and a
    distribution object per env step.
    """

    def __init__(self, actor: Layers, critic: Layers, policy: ActorCriticPolicy) -> None:
        self.actor, self.critic = actor, critic
        assert isinstance(policy.action_net, nn.Linear), "checked by of()"
        self.action_net, self.value_net = policy.action_net, policy.value_net
        self.action_shape: tuple[int, ...] = policy.action_space.shape or ()
        # The written-out backward passes (value_loss_and_grad, clip_loss_and_grad) need one kind of
        # activation throughout a network.
        self.critic_activation, self.actor_activation = (_one_kind(critic), _one_kind(actor))

    @classmethod
    def of(cls, policy: ActorCriticPolicy) -> LeanActorCritic | None:
        """The lean path for ``policy``, or None where it has anything else (images, an extractor
        other than SB3's flatten, continuous actions, other layers)."""
        extractors = (policy.pi_features_extractor, policy.vf_features_extractor)
        if not speed.enabled("lean"):
            return None
        if not isinstance(policy.observation_space, spaces.Box) or len(policy.observation_space.shape) != 1:
            return None
        if not all(type(e) is FlattenExtractor for e in extractors):  # shared or not: no parameters
            return None
        if not isinstance(policy.action_dist, CategoricalDistribution):
            return None
        if not (type(policy.action_net) is nn.Linear and type(policy.value_net) is nn.Linear):
            return None
        actor, critic = _mlp(policy.mlp_extractor.policy_net), _mlp(policy.mlp_extractor.value_net)
        return None if actor is None or critic is None else cls(actor, critic, policy)

    @staticmethod
    def _run(layers: Layers, out: th.Tensor, inputs: list[th.Tensor] | None = None) -> th.Tensor:
        """The MLP's output; with ``inputs``, each layer's input and the output are appended to it
        (what a written-out backward needs, the output being the next layer's input)."""
        for linear, activation in layers:
            if inputs is not None:
                inputs.append(out)
            out = activation(th.addmm(linear.bias, out, linear.weight.t()))
        if inputs is not None:
            inputs.append(out)
        return out

    @staticmethod
    def _linear(linear: nn.Linear, x: th.Tensor) -> th.Tensor:
        return th.addmm(linear.bias, x, linear.weight.t())

    def values(self, obs: th.Tensor) -> th.Tensor:
        """``predict_values(obs)``: the same calls (and autograd graph) without module dispatch."""
        return self._linear(self.value_net, self._run(self.critic, obs.float().flatten(1)))

    @th.no_grad()
    def value_loss_and_grad(self, obs: th.Tensor, returns: th.Tensor, scale: float = 1.0) -> th.Tensor:
        """``F.mse_loss(values(obs).flatten(), returns)``, with the critic's gradients of it written
        into its parameters' ``.grad`` (overwritten, not accumulated) as autograd computes them, bit
        for bit (:func:`~custom_policies.speed.dense.dense_backward`, tested), but with no graph.
        Needs :attr:`critic_activation`.

        :param scale: the loss's weight in the loss autograd would differentiate (SB3's ``vf_coef``
            in ``policy_loss + vf_coef * value_loss``): the gradients are those of ``scale * loss``;
            the loss returned is unscaled. ``F.mse_loss(returns, values)``, SB3's order of the
            arguments, has the same value and gradient (tested)."""
        assert self.critic_activation is not None, "one kind of activation in the critic"
        inputs: list[th.Tensor] = []
        values = self._linear(
            self.value_net, self._run(self.critic, obs.float().flatten(1), inputs)
        ).flatten()
        loss = F.mse_loss(values, returns)
        grad = th.ops.aten.mse_loss_backward(
            th.full_like(loss, scale), values, returns, 1
        )  # MseLossBackward0
        layers = [linear for linear, _ in self.critic] + [self.value_net]
        dense_backward(layers, grad.view(-1, 1), inputs, self.critic_activation)  # flatten's ViewBackward0
        return loss

    @th.no_grad()
    def actor_pass(self, obs: th.Tensor, actions: th.Tensor) -> ActorPass:
        """:meth:`log_prob`'s arithmetic without a graph, keeping what :meth:`clip_loss_and_grad`
        needs."""
        inputs: list[th.Tensor] = []
        raw = self._linear(self.action_net, self._run(self.actor, obs.float().flatten(1), inputs))
        lse = raw.logsumexp(dim=-1, keepdim=True)
        index = actions.long().unsqueeze(-1)
        return ActorPass((raw - lse).gather(-1, index).squeeze(-1), inputs, raw, lse, index)

    @th.no_grad()
    def clip_loss_and_grad(
        self, actor: ActorPass, old_log_prob: th.Tensor, advantages: th.Tensor, clip_range: float
    ) -> th.Tensor:
        """PPO's -L_CLIP (``PaperPPO._actor_loss``) of ``actor``'s log-probabilities, with the actor's
        gradients of it written into its parameters' ``.grad`` (overwritten) as autograd computes
        them, bit for bit (tested): each backward formula autograd applies, in its order, down to
        the logits, then :func:`~custom_policies.speed.dense.dense_backward`. Needs
        :attr:`actor_activation`."""
        assert self.actor_activation is not None, "one kind of activation in the actor"
        ratio, unclipped_term, clipped_term = clip_terms(actor.log_prob, old_log_prob, advantages, clip_range)
        loss = -th.min(unclipped_term, clipped_term).mean()
        grad = th.ones_like(loss).neg()  # NegBackward0 of the root's ones
        grad = grad.expand(unclipped_term.shape) / unclipped_term.numel()  # MeanBackward0
        tie = unclipped_term == clipped_term  # MinimumBackward0: a tie splits the gradient
        to_unclipped = th.where(tie, grad / 2, grad).masked_fill_(unclipped_term > clipped_term, 0)
        to_clipped = th.where(tie, grad / 2, grad).masked_fill_(unclipped_term < clipped_term, 0)
        inside = (ratio >= 1 - clip_range).logical_and_(ratio <= 1 + clip_range)  # ClampBackward1
        to_ratio = to_unclipped * advantages + th.where(inside, to_clipped * advantages, th.zeros(()))
        to_log_prob = (to_ratio * ratio).unsqueeze(-1)  # ExpBackward0, SubBackward0, SqueezeBackward
        to_logits = th.zeros_like(actor.raw).scatter_add_(-1, actor.index, to_log_prob)  # GatherBackward0
        to_lse = (-to_logits).sum(-1, keepdim=True)  # SubBackward0's other, summed to its shape
        to_raw = to_logits + to_lse * (actor.raw - actor.lse).exp()  # LogsumexpBackward0
        layers = [linear for linear, _ in self.actor] + [self.action_net]
        dense_backward(layers, to_raw, actor.inputs, self.actor_activation)
        return loss

    def log_prob(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """``get_distribution(obs).log_prob(actions)`` for discrete actions of shape (batch,): the
        same calls (and autograd graph) without module dispatch or a distribution object."""
        raw = self._linear(self.action_net, self._run(self.actor, obs.float().flatten(1)))
        logits = raw - raw.logsumexp(dim=-1, keepdim=True)
        return logits.gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)

    def raw_logits(self, obs: th.Tensor) -> th.Tensor:
        """The actor's logits before ``Categorical`` normalises them (the action net's output)."""
        return self._linear(self.action_net, self._run(self.actor, obs.float().flatten(1)))

    def greedy(self, obs: th.Tensor) -> th.Tensor:
        """``_predict(obs, deterministic=True)``: the most probable action of each row, the actor alone."""
        raw = self.raw_logits(obs)
        logits = raw - raw.logsumexp(dim=-1, keepdim=True)  # Categorical(logits=raw)
        return th.argmax(F.softmax(logits, dim=-1), dim=1).reshape((-1, *self.action_shape))

    def __call__(self, obs: th.Tensor, deterministic: bool) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        features = obs.float().flatten(1)
        values = self._linear(self.value_net, self._run(self.critic, features))
        raw = self._linear(self.action_net, self._run(self.actor, features))
        logits = raw - raw.logsumexp(dim=-1, keepdim=True)  # Categorical(logits=raw)
        probs = F.softmax(logits, dim=-1)  # Categorical.probs
        if deterministic:
            actions = th.argmax(probs, dim=1)
        else:
            # torch.multinomial's own path for one draw a row, without its checks (two host syncs):
            # argmax of p / q, q ~ Exp(1) from the same generator. NaN logits, which its check would
            # refuse, are refused once a rollout instead (custom_policies.speed.lean.RefusesNanRollouts).
            rows = probs.reshape(-1, probs.shape[-1])
            noise = th.empty_like(rows).exponential_(1)
            actions = th.div(rows, noise, out=noise).argmax(-1, keepdim=True).T.reshape(probs.shape[:-1])
        log_prob = logits.gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)  # Categorical.log_prob
        return actions.reshape((-1, *self.action_shape)), values, log_prob
