"""Greedy actions for the test and the periodic evaluations, without SB3's per-call work.

A greedy test episode of CartPole is up to 500 ``predict`` calls on one observation. For SB3's own
policies each call switches the policy to eval mode (a walk over every submodule), copies and
checks the observation, runs some ten module calls and, for an actor-critic, builds a distribution
object: about 0.2 ms, several times the network's arithmetic. A test of 100 episodes at 500 is
50,000 such calls, about 15 s of one core.

:func:`greedy_actions` gives, for the policies it knows, the same arithmetic as their ``_predict``
with ``deterministic=True`` (the same torch calls in the same order, so the same actions bit for
bit, tested) without that work:

- SB3's ``DQNPolicy`` (and the harness's ``PaperQPolicy``) over a plain dense ReLU Q-network:
  argmax of Q;
- sb3-contrib's ``QRDQNPolicy`` over a plain ReLU ``QuantileNetwork``: argmax of the quantiles' mean;
- SB3's ``ActorCriticPolicy`` (PPO, TRPO) with an MLP over a flat observation and discrete actions:
  argmax of ``Categorical(logits=...)``'s probabilities
  (:meth:`~custom_policies.ppo.policies.LeanActorCritic.greedy`).

Anything else (another policy class or subclass that changes its prediction, a CNN, a dueling
head) gets None, and its caller uses ``model.predict``.

A batched forward rounds differently from a forward of one row (the matrix products sum in another
order), so the greedy actions of a batch could differ from those of its rows one at a time where a
row's two best actions are within rounding of each other. :func:`greedy_scores` gives the scores the
greedy action is the argmax of, and :func:`sure_argmax` the rows where the batch's argmax is that of
the row alone beyond doubt; a caller plays the other rows one at a time, and so batches greedy
episodes without changing one action.

Part of the lean forwards (gain 1.21-1.57; the table in :mod:`custom_policies.speed`); off:
``HARNESS_SPEED_OFF=lean``, and ``test.batch: 1`` for one episode at a time.
"""

from __future__ import annotations

from functools import partial

import torch as th
from sb3_contrib.qrdqn.policies import QRDQNPolicy, QuantileNetwork
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.dqn.policies import DQNPolicy
from torch import nn

from custom_policies import speed
from custom_policies.dqn.policies import dense_greedy_actions, dense_layers, dense_values, relu_layers
from custom_policies.ppo.policies import LeanActorCritic
from custom_policies.speed.lean import GreedyActions


def _keeps(policy: BasePolicy, base: type[BasePolicy], *methods: str) -> bool:
    """Whether ``policy``'s class keeps ``base``'s own ``methods`` (a subclass may change them)."""
    return all(getattr(type(policy), name) is getattr(base, name) for name in methods)


def quantile_layers(network: nn.Module) -> list[nn.Linear] | None:
    """The Linear layers of sb3-contrib's own ``QuantileNetwork`` over flat observations with ReLU
    between them, or None for anything else: what the greedy path below and
    :meth:`~custom_policies.qrdqn.LeanQRDQN.train` compute without module dispatch."""
    if type(network) is not QuantileNetwork or type(network.features_extractor) is not FlattenExtractor:
        return None
    if not speed.enabled("lean"):
        return None
    return relu_layers(network.quantile_net)


def greedy_paths(policy: BasePolicy) -> tuple[GreedyActions | None, GreedyActions | None]:
    """(:func:`greedy_actions`, :func:`greedy_scores`) of ``policy``: one dispatch for both, for a
    caller that wants both."""
    if isinstance(policy, DQNPolicy) and _keeps(policy, DQNPolicy, "_predict", "forward"):
        q_net = policy.q_net
        q_layers = dense_layers(q_net)  # SB3's QNetwork or the harness's, plain dense ReLU
        if q_layers is not None:
            return partial(dense_greedy_actions, q_layers), partial(dense_values, q_layers)
        extractor, dtype = q_net.features_extractor, getattr(q_net, "features_dtype", None)  # SB3's: none
        flat32 = type(extractor) is FlattenExtractor and dtype is None
        return None, q_net if flat32 else None  # e.g. a dueling head: its own forward, batched
    if isinstance(policy, QRDQNPolicy) and _keeps(policy, QRDQNPolicy, "_predict", "forward"):
        network = policy.quantile_net
        layers = quantile_layers(network)
        if layers is not None:
            shape = (-1, network.n_quantiles, int(network.action_space.n))

            def mean_quantiles(obs: th.Tensor) -> th.Tensor:  # QuantileNetwork._predict's argmax
                return dense_values(layers, obs).view(shape).mean(dim=1)

            return (lambda obs: mean_quantiles(obs).argmax(dim=1).reshape(-1)), mean_quantiles
    if isinstance(policy, ActorCriticPolicy) and _keeps(
        policy, ActorCriticPolicy, "_predict", "get_distribution", "extract_features"
    ):
        lean = LeanActorCritic.of(policy)
        if lean is not None:
            return lean.greedy, lean.raw_logits
    return None, None


def greedy_actions(policy: BasePolicy) -> GreedyActions | None:
    """``policy._predict(obs, deterministic=True)``'s arithmetic without module dispatch, or None
    where ``policy`` is not one of the module docstring's (its caller then uses ``predict``)."""
    return greedy_paths(policy)[0]


SURE_GAP = 1e-4
"""A row's argmax is sure where its best score leads the next by more than ``SURE_GAP * (1 + |best|)``:
some hundred times the difference a batched float32 forward of these networks makes (a few units in
the seventh digit), and far above the rounding between raw logits and their softmax."""


def greedy_scores(policy: BasePolicy) -> GreedyActions | None:
    """Observations (batch, ...) -> per-row scores (batch, actions) whose argmax is ``policy``'s greedy
    action wherever it is sure (:func:`sure_argmax`): Q-values, mean quantiles, or an actor's raw
    logits (the softmax of their normalised form keeps their order beyond rounding); for the float32
    MLP policies :func:`greedy_actions` covers and any DQN policy keeping SB3's ``_predict`` over a
    float32 Q-network on flat observations (a dueling head: Q = V + A - mean A); else None."""
    return greedy_paths(policy)[1]


def sure_argmax(scores: th.Tensor) -> tuple[th.Tensor, list[int]]:
    """The argmax of each row of ``scores`` and the rows where it is not sure (within
    :data:`SURE_GAP` of a tie, or not finite): those a caller decides one row at a time."""
    if scores.shape[1] < 2:
        return scores.argmax(dim=1), []
    top = scores.topk(2, dim=1).values
    sure = (top[:, 0] - top[:, 1]) > SURE_GAP * (1 + top[:, 0].abs())  # NaN: not sure
    return scores.argmax(dim=1), th.nonzero(~sure).flatten().tolist()
