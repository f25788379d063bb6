"""Methods: each one declared entry owning all that the harness knows about it.

An entry names the algorithm class and its policy, the keys the method decides itself (``fixed``),
the effective policy defaults, and the value estimate logged as ``q_value``. The algo keys an
experiment may set, and their defaults, are the class's own keyword arguments (read from its
signature), so a run's config.yaml can show every value that took effect. The name tables below
(activations, optimizers, extractors, inits) are the one list of each kind of name.
"""

from __future__ import annotations

import functools
import inspect
import sys
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import torch as th
from sb3_contrib.qrdqn.policies import QRDQNPolicy
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor, NatureCNN
from stable_baselines3.dqn.policies import DQNPolicy
from torch import nn

from custom_policies import KeypointCNN, PaperCNN, PaperDQN, PaperPPO, SmallCNN
from custom_policies.initializers import INIT_SCHEMES
from custom_policies.ppo import LeanPPO
from custom_policies.qrdqn import LeanQRDQN
from custom_policies.speed.rmsprop import ChunkedRMSprop
from custom_policies.trpo import LeanTRPO
from harness.core.errors import HarnessError

ACTIVATIONS: dict[str, type[nn.Module]] = {
    "relu": nn.ReLU,
    "tanh": nn.Tanh,
    "elu": nn.ELU,
    "leaky_relu": nn.LeakyReLU,
}
OPTIMIZERS: dict[str, type[th.optim.Optimizer]] = {
    "adam": th.optim.Adam,  # every algorithm runs it as FlatAdam (harness.training.build: the same bits)
    "rmsprop": ChunkedRMSprop,  # torch's RMSprop bit for bit, without 0.5 GB temporaries
    "sgd": th.optim.SGD,
    "adamw": th.optim.AdamW,
}
EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {
    "flatten": FlattenExtractor,  # SB3's default for vector observations
    "paper": PaperCNN,
    "nature": NatureCNN,
    "small": SmallCNN,  # a small strided CNN, sized for this CPU
    "keypoints": KeypointCNN,  # CNN over the stacked frames + spatial soft-argmax: where things are
}
INITS: tuple[str, ...] = INIT_SCHEMES

# policy section key -> the SB3 policy keyword it sets
POLICY_KEYWORDS: dict[str, str] = {
    "net_arch": "net_arch",
    "activation": "activation_fn",
    "init": "init",
    "dueling": "dueling",
    "optimizer": "optimizer_class",
    "optimizer_kwargs": "optimizer_kwargs",
    "ortho_init": "ortho_init",
    "n_quantiles": "n_quantiles",
    "extractor": "features_extractor_class",
    "extractor_kwargs": "features_extractor_kwargs",
    "share_extractor": "share_features_extractor",
    "normalize_images": "normalize_images",
}
# Arguments the harness passes itself, or classes the method fixes: never an experiment's.
RESERVED = frozenset(
    {
        "self",
        "policy",
        "env",
        "policy_kwargs",
        "seed",
        "device",
        "verbose",
        "tensorboard_log",
        "_init_setup_model",
        "replay_buffer_class",
        "rollout_buffer_class",
    }
)

ValueEstimate = Callable[[BasePolicy, th.Tensor], th.Tensor]
PolicyDefaults = Callable[[Mapping[str, Any], Mapping[str, Any], bool], dict[str, Any]]


def max_q(policy: BasePolicy, obs: th.Tensor) -> th.Tensor:
    """max_a Q(s, a) of a DQN policy."""
    assert isinstance(policy, DQNPolicy)
    return policy.q_net(obs).max(dim=1).values


def max_mean_quantile(policy: BasePolicy, obs: th.Tensor) -> th.Tensor:
    """max_a of the mean quantile of a QR-DQN policy."""
    assert isinstance(policy, QRDQNPolicy)
    return policy.quantile_net(obs).mean(dim=1).max(dim=1).values


def critic_value(policy: BasePolicy, obs: th.Tensor) -> th.Tensor:
    """V(s) of an actor-critic policy."""
    assert isinstance(policy, ActorCriticPolicy)
    return policy.predict_values(obs).flatten()


def _mlp_head(given: Mapping[str, Any], pixels: bool, hidden: Any) -> dict[str, Any]:
    """Defaults every SB3 policy shares: the extractor, and no hidden layers after NatureCNN."""
    extractor = given.get("extractor", "flatten")
    return {
        "net_arch": [] if extractor == "nature" else hidden,
        "extractor": extractor,
        "optimizer": "adam",
        "normalize_images": not pixels,  # binarised frames are already 0/1
    }


def q_policy_defaults(given: Mapping[str, Any], algo: Mapping[str, Any], pixels: bool) -> dict[str, Any]:
    """SB3's DQNPolicy (and PaperQPolicy's init and dueling): ReLU, Adam with torch's defaults."""
    return {
        **_mlp_head(given, pixels, [64, 64]),
        "activation": "relu",
        "optimizer_kwargs": {},
        "init": "sb3",
        "dueling": False,
    }


def quantile_policy_defaults(
    given: Mapping[str, Any], algo: Mapping[str, Any], pixels: bool
) -> dict[str, Any]:
    """sb3-contrib's QRDQNPolicy: 200 quantiles; QRDQN itself gives Adam eps = 0.01 / batch_size."""
    explicit_optimizer = "optimizer" in given
    return {
        **_mlp_head(given, pixels, [64, 64]),
        "activation": "relu",
        "optimizer_kwargs": {} if explicit_optimizer else {"eps": 0.01 / algo["batch_size"]},
        "n_quantiles": 200,
    }


def actor_critic_defaults(given: Mapping[str, Any], algo: Mapping[str, Any], pixels: bool) -> dict[str, Any]:
    """SB3's ActorCriticPolicy: tanh, 64-64 actor and critic, orthogonal init, Adam eps 1e-5."""
    optimizer = given.get("optimizer", "adam")
    init = given.get("init", "sb3")
    return {
        **_mlp_head(given, pixels, {"pi": [64, 64], "vf": [64, 64]}),
        "activation": "tanh",
        "optimizer_kwargs": {"eps": 1e-5} if optimizer == "adam" else {},
        "init": init,
        "ortho_init": init == "sb3",  # a Keras init replaces SB3's orthogonal one
    }


@dataclass(frozen=True)
class Method:
    """One method: what to build, what it decides itself, and what the logger reads from it.

    :param algo_class: the SB3 algorithm class; its keyword arguments are the allowed algo keys.
    :param policy: the policy alias passed to ``algo_class``.
    :param summary: one line for listings.
    :param value_estimate: the value logged per episode as ``q_value`` (max Q, or V).
    :param policy_defaults: the policy section's effective defaults (harness names), given the
        experiment's policy and resolved algo sections and whether observations are pixels.
    :param fixed: dotted keys the method decides (e.g. ``algo.target_mode``); an experiment may
        restate them but not change them.
    :param explores: epsilon-greedy exploration, logged as ``epsilon``.
    """

    algo_class: type[BaseAlgorithm]
    policy: str
    summary: str
    value_estimate: ValueEstimate
    policy_defaults: PolicyDefaults
    fixed: Mapping[str, Any] = field(default_factory=dict)
    explores: bool = False

    @property
    def policy_class(self) -> type[BasePolicy]:
        return self.algo_class.policy_aliases[self.policy]

    def algo_defaults(self) -> dict[str, Any]:
        """Every algo key this method accepts, with its class default."""
        return {k: v for k, v in _signature_defaults(self.algo_class) if k not in RESERVED}

    def algo_hints(self) -> dict[str, Any]:
        """The type annotation of each algo key, where it can be evaluated (for the schema's checks)."""
        return dict(_signature_hints(self.algo_class))

    def class_default(self, name: str) -> Any:
        """The algorithm class's default for keyword ``name``, reserved ones too (e.g. buffer classes)."""
        return dict(_signature_defaults(self.algo_class)).get(name)

    def policy_keys(self) -> set[str]:
        """The policy section keys this method's policy accepts."""
        accepted = {name for name, _ in _signature_defaults(self.policy_class)}
        return {key for key, keyword in POLICY_KEYWORDS.items() if keyword in accepted - RESERVED}


def extractor_arguments(name: str) -> tuple[str, ...]:
    """The arguments ``policy.extractor_kwargs`` may give extractor ``name`` (SB3 passes the
    observation space itself)."""
    extractor: type = EXTRACTORS[name]  # hashable as a class, whatever nn.Module's stubs say
    return tuple(k for k, _ in _signature_defaults(extractor) if k not in ("self", "observation_space"))


@functools.cache
def _signature_defaults(cls: type) -> tuple[tuple[str, Any], ...]:
    """``cls(...)``'s keyword arguments and defaults, following ``**kwargs`` up the class hierarchy
    (a subclass's default wins)."""
    found: dict[str, Any] = {}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        params = inspect.signature(init).parameters.values()
        for p in params:
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in found:
                found[p.name] = None if p.default is inspect.Parameter.empty else p.default
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return tuple(found.items())


@functools.cache
def _signature_hints(cls: type) -> tuple[tuple[str, Any], ...]:
    """Evaluated annotations of ``cls(...)``'s keyword arguments, as :func:`_signature_defaults` walks
    them; an annotation naming a type-checking-only import is left out (unchecked)."""
    found: dict[str, Any] = {}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        namespace = {**vars(typing), **vars(sys.modules[klass.__module__])}
        params = inspect.signature(init).parameters.values()
        for p in params:
            if p.name in found or p.annotation is inspect.Parameter.empty:
                continue
            try:
                found[p.name] = (
                    eval(p.annotation, namespace) if isinstance(p.annotation, str) else p.annotation
                )
            except Exception:  # e.g. a name imported under TYPE_CHECKING only
                continue
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return tuple(found.items())


def _paper_dqn(summary: str, target_mode: str, dueling: bool = False) -> Method:
    """A member of the paper's DQN family: PaperDQN, whose target mode (and head) the method decides."""
    fixed = {"algo.target_mode": target_mode, "policy.dueling": dueling}
    return Method(PaperDQN, "PaperQPolicy", summary, max_q, q_policy_defaults, fixed, explores=True)


SB3_DQN: Mapping[str, Any] = {
    "algo.target_mode": "target",
    "algo.loss": "huber",
    "algo.exploration_decay": None,
    "policy.init": "sb3",
    "policy.dueling": False,
}
"""What makes PaperDQN SB3's DQN: its target network, smooth L1 loss, linear epsilon schedule and
QNetwork. With these PaperDQN's step is SB3's arithmetic on the written-out gradient, and a run
learns SB3's DQN's weights bit for bit (tests/test_sb3_rows.py); PaperDQN's other defaults are SB3's."""

METHODS: dict[str, Method] = {
    "dqn": _paper_dqn("the paper's DQN: no target network", "online"),
    "dqn-target": _paper_dqn("DQN with a target network (SB3's targets, the paper's settings)", "target"),
    "ddqn": _paper_dqn("Double DQN", "double"),
    "dueling-ddqn": _paper_dqn("Dueling Double DQN", "double", dueling=True),
    "ppo": Method(
        PaperPPO,
        "MlpPolicy",
        "the paper's PPO: two optimizers, 80/80 full-batch iterations",
        critic_value,
        actor_critic_defaults,
    ),
    "sb3-ppo": Method(
        LeanPPO,
        "MlpPolicy",
        "Stable-Baselines3 PPO (its update's gradients written out: SB3's bits)",
        critic_value,
        actor_critic_defaults,
    ),
    "sb3-dqn": Method(
        PaperDQN,
        "PaperQPolicy",
        "Stable-Baselines3 DQN (SB3's targets, loss and schedule on PaperDQN's lean path: SB3's bits)",
        max_q,
        q_policy_defaults,
        SB3_DQN,
        explores=True,
    ),
    "qrdqn": Method(
        LeanQRDQN,
        "MlpPolicy",
        "sb3-contrib QR-DQN",
        max_mean_quantile,
        quantile_policy_defaults,
        explores=True,
    ),
    "trpo": Method(LeanTRPO, "MlpPolicy", "sb3-contrib TRPO", critic_value, actor_critic_defaults),
}


def get_method(name: str, source: str = "config") -> Method:
    """The entry for ``name``; an unknown name is a HarnessError listing the known ones."""
    if name not in METHODS:
        raise HarnessError(f"{source}: unknown method {name!r}; known: {', '.join(METHODS)}")
    return METHODS[name]
