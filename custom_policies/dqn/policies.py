"""The DQN family's policies: an autocast features extractor, the dueling head, Keras init."""

from __future__ import annotations

from functools import partial
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork
from torch import nn

from custom_policies import speed
from custom_policies.initializers import init_weights
from custom_policies.speed.lean import GreedyActions, ShortGreedyPredict, SkipsRedundantModeSwitch


class PaperQNetwork(QNetwork):
    """SB3's Q-network whose features extractor may run under autocast (``features_dtype``).

    Convolutions gain most from bf16; the dense layers stay fp32, so a 134M-weight layer is never
    cast to bf16 (at batch size 1, the cast would cost more than the fp32 product).
    """

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)

    features_dtype: th.dtype | None = None

    def head(self, features: th.Tensor) -> th.Tensor:
        """Q-values from features: the dense layers after the features extractor."""
        return self.q_net(features)

    def forward(self, obs: PyTorchObs) -> th.Tensor:
        return self.head(self.extract_features(obs, self.features_extractor))

    def extract_features(self, obs: PyTorchObs, features_extractor: BaseFeaturesExtractor) -> th.Tensor:
        if self.features_dtype is None:
            return super().extract_features(obs, features_extractor)
        with th.autocast(self.device.type, dtype=self.features_dtype):
            features = super().extract_features(obs, features_extractor)
        return features.float()


class DuelingQNetwork(PaperQNetwork):
    """Q-network whose last layer is split into V (1 unit) and A (n units): Q = V + A - mean(A)."""

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        del self.q_net
        self.trunk = nn.Sequential(*create_mlp(self.features_dim, -1, self.net_arch, self.activation_fn))
        hidden = self.net_arch[-1] if self.net_arch else self.features_dim
        self.value_head = nn.Linear(hidden, 1)
        self.advantage_head = nn.Linear(hidden, int(self.action_space.n))

    def head(self, features: th.Tensor) -> th.Tensor:
        hidden = self.trunk(features)
        advantage = self.advantage_head(hidden)
        return self.value_head(hidden) + advantage - advantage.mean(dim=1, keepdim=True)


def dense_layers(q_net: nn.Module, head: bool = False) -> list[nn.Linear] | None:
    """The Linear layers of a plain dense ReLU Q-network (Linear, ReLU, ..., Linear), or None: a
    :class:`PaperQNetwork` or SB3's own QNetwork.

    :param head: accept any features extractor before them (a CNN: the caller then runs it), and
        give the layers of the head alone; by default the network must be those layers alone
        (SB3's FlattenExtractor, no autocast).
    """
    if type(q_net) not in (PaperQNetwork, QNetwork) or not speed.enabled("lean"):  # not a dueling head
        return None
    features_dtype = getattr(q_net, "features_dtype", None)  # SB3's own QNetwork has none
    alone = isinstance(q_net.features_extractor, FlattenExtractor) and features_dtype is None
    return relu_layers(q_net.get_submodule("q_net")) if head or alone else None


def relu_layers(sequential: nn.Module) -> list[nn.Linear] | None:
    """The Linear layers of ``sequential`` if it is Linear, ReLU, ..., Linear (SB3's ``create_mlp``
    with ReLU and an output layer), each with a bias; else None."""
    modules = list(sequential.children())
    linears = modules[0::2]
    if not linears or not all(type(m) is nn.Linear and m.bias is not None for m in linears):
        return None
    if not all(type(m) is nn.ReLU for m in modules[1::2]) or len(modules) != 2 * len(linears) - 1:
        return None
    return linears  # type: ignore[return-value]  # each checked to be nn.Linear above


def dense_values(layers: list[nn.Linear], obs: th.Tensor, inputs: list[th.Tensor] | None = None) -> th.Tensor:
    """Q(s, .) of the network ``layers`` form, with F.linear's and ReLU's own calls and no module
    dispatch (a forward pass of the paper's network through nn.Module costs about as much again).

    :param inputs: if given, each layer's input is appended to it (what a backward pass needs).
    """
    out = obs.float().flatten(1)
    last = len(layers) - 1
    for index, layer in enumerate(layers):
        if inputs is not None:
            inputs.append(out)
        out = th.addmm(layer.bias, out, layer.weight.t())  # F.linear's own call for 2-D input
        if index < last:
            out = th.relu_(out)  # in place: the product's output is still in cache, a new buffer is not
    return out


def dense_greedy_actions(layers: list[nn.Linear], obs: th.Tensor) -> th.Tensor:
    """``QNetwork._predict``'s greedy actions, shape (batch,), for the network ``layers`` form
    (:func:`dense_values`, without module dispatch)."""
    return dense_values(layers, obs).argmax(dim=1).reshape(-1)


class PaperQPolicy(ShortGreedyPredict, SkipsRedundantModeSwitch, DQNPolicy):
    """SB3's DQN policy with a dueling head, a named weight init, and the extractor's autocast dtype.

    Mode switches skip SB3's redundant walks, and ``predict`` takes a short path for batched array
    observations (:mod:`custom_policies.speed.lean`).
    """

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Discrete,
        *args: Any,
        dueling: bool = False,
        init: str = "sb3",
        features_dtype: th.dtype | None = None,
        **kwargs: Any,
    ) -> None:
        self.dueling = dueling
        self.init = init
        self.features_dtype = features_dtype
        super().__init__(observation_space, action_space, *args, **kwargs)

    def short_greedy(self) -> GreedyActions | None:
        """QNetwork._predict's arithmetic without module dispatch, for a plain dense ReLU network."""
        layers = dense_layers(self.q_net)
        return partial(dense_greedy_actions, layers) if layers is not None else None

    def make_q_net(self) -> QNetwork:
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        q_net = (DuelingQNetwork if self.dueling else PaperQNetwork)(**net_args)
        q_net.features_dtype = self.features_dtype
        init_weights(q_net, self.init)
        return q_net.to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {
            **super()._get_constructor_parameters(),
            "dueling": self.dueling,
            "init": self.init,
            "features_dtype": self.features_dtype,
        }
