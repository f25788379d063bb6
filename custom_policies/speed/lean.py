"""Per-step costs removed without changing a result: mode switches, checks, denormal arithmetic.

SB3 switches a policy to eval mode at every ``predict`` and to train mode at every ``train()``; each
switch walks every submodule, and changes nothing for a network without dropout or batch norm.
torch.distributions validates every distribution it builds and every sample it scores; SB3 builds
one Categorical per env step and per update iteration. Neither changes a number: the mode of such a
network is a flag, and validation only checks.

Denormal floats (below 1.2e-38) take a slow microcode path on x86: RMSprop's square averages of
weights whose gradient stays zero (dead ReLU units) decay into that range, and from then on each
square root and product over them costs about forty times a normal one. TensorFlow, which the paper's
Keras ran on, and XLA (JAX, SBX) flush denormals to zero in every kernel; :func:`flushed_denormals`
does the same for a training run.

Gain of the lean forwards over SB3's module calls: 1.21-1.57 on the rows' training (the table in
:mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=lean`` (denormal flushing:
``algo.flush_denormal: false``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Literal, Self

import numpy as np
import torch as th
from sb3_contrib.qrdqn.policies import QuantileNetwork
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.torch_layers import FlattenExtractor, MlpExtractor, NatureCNN
from stable_baselines3.dqn.policies import QNetwork
from torch import nn

from custom_policies import speed

MODE_FREE_MODULES: tuple[type[nn.Module], ...] = (
    nn.Linear,
    nn.Conv2d,
    nn.ReLU,
    nn.Tanh,
    nn.ELU,
    nn.LeakyReLU,
    nn.Sigmoid,
    nn.Identity,
    nn.Flatten,
    nn.MaxPool2d,
    nn.Sequential,
    nn.ModuleList,
    nn.ModuleDict,
    FlattenExtractor,
    NatureCNN,
    MlpExtractor,
    QNetwork,
    QuantileNetwork,
)
"""torch's and SB3's modules whose forward never reads ``training`` (torch's mode-dependent ones are
dropout and the normalisation layers); any other class opts in with its own ``mode_free = True``
(a subclass must say so again: it may add what its parent lacks)."""


def mode_matters(module: nn.Module) -> bool:
    """Whether train/eval mode can change what ``module`` computes: some submodule is neither one of
    :data:`MODE_FREE_MODULES` nor a class that declares ``mode_free = True``."""
    return not all(
        type(m) in MODE_FREE_MODULES or type(m).__dict__.get("mode_free", False) for m in module.modules()
    )


class SkipsRedundantModeSwitch(BaseModel):
    """Mixin for an SB3 policy: ``set_training_mode`` does nothing when it would change no result.

    That is when the policy is already in ``mode`` (the policy's own ``training`` flag, which SB3
    sets with its networks', tells), and always when no submodule's forward depends on the mode
    (:func:`mode_matters`: a network without dropout or batch norm). SB3's off-policy loop switches
    to eval mode to act and back to train mode to learn, so with train_freq 1 each env step walks
    every submodule twice; the paper's DQN pays about 0.17 ms an env step for that.
    """

    _mode_matters: bool | None = None  # decided at the first switch, once the networks exist

    def set_training_mode(self, mode: bool) -> None:
        if self._mode_matters is None:
            self._mode_matters = mode_matters(self) or not speed.enabled("lean")
        if self._mode_matters and mode != self.training:
            super().set_training_mode(mode)


GreedyActions = Callable[[th.Tensor], th.Tensor]
"""A batch of observations (a tensor on the policy's device) -> its greedy actions, shape (batch,)."""


class ShortGreedyPredict(BasePolicy):
    """Mixin for a value-based SB3 policy (DQN's, QR-DQN's, whose ``_predict`` is greedy whatever
    ``deterministic`` says): ``predict`` of a batch of array observations takes a short path.

    The short path does what SB3's ``BasePolicy.predict`` does for such a batch (eval mode, a tensor
    on the policy's device, the greedy actions, a numpy array of shape (n_envs,)) without its
    per-call checks and copies: a tenth of a millisecond an env step. The actions come from
    :meth:`short_greedy` where it gives a function, else from ``_predict``. Anything else (one
    unbatched observation, a dict) goes to SB3's path.
    """

    # The short greedy function and a parameter whose device the observations go to (read at each
    # call, so a policy moved with .to() follows); False: not decided yet.
    _greedy: tuple[GreedyActions | None, th.Tensor | None] | Literal[False] = False

    def short_greedy(self) -> GreedyActions | None:
        """``_predict``'s arithmetic without module dispatch, or None (then ``_predict`` serves);
        asked once, at the first short-path call: the networks do not change their architecture."""
        return None

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        space_shape = self.observation_space.shape
        if not isinstance(observation, np.ndarray) or observation.shape[1:] != space_shape or not space_shape:
            return super().predict(observation, state, episode_start, deterministic)
        self.set_training_mode(False)
        if self._greedy is False:
            short = self.short_greedy() if speed.enabled("lean") else None
            self._greedy = (short, next(self.parameters(), None))
        greedy, parameter = self._greedy
        with th.inference_mode():  # self.device would walk the modules for a parameter at each call
            obs = th.as_tensor(observation, device=parameter.device if parameter is not None else self.device)
            actions = greedy(obs) if greedy is not None else self._predict(obs, deterministic)
        return actions.cpu().numpy(), state


class UncheckedCategoricalDistribution(CategoricalDistribution):
    """SB3's categorical distribution, built without torch.distributions' argument validation.

    The logits SB3 passes are a network's output and the actions scored are the distribution's own
    samples or the rollout's, so the checks can only pass; the arithmetic is torch's Categorical.
    """

    def proba_distribution(self, action_logits: th.Tensor) -> UncheckedCategoricalDistribution:
        self.distribution = th.distributions.Categorical(logits=action_logits, validate_args=False)
        return self

    @classmethod
    def replacing(cls, distribution: Any) -> Any:
        """``distribution`` itself, or the unchecked one of its size where it is SB3's categorical."""
        if type(distribution) is CategoricalDistribution and speed.enabled("lean"):
            return cls(distribution.action_dim)
        return distribution


NAN_ROLLOUT = "probability tensor contains either `inf`, `nan` or element < 0"  # torch.multinomial's words


class RefusesNanRollouts(OnPolicyAlgorithm):
    """Mixin for an on-policy algorithm whose policy draws its actions on the lean path
    (:class:`~custom_policies.ppo.policies.LeanActorCritic`), which leaves out ``torch.multinomial``'s
    per-draw check of the probabilities (two host syncs an env step). A rollout with a NaN or
    infinite log-probability is refused once it is collected, with torch's own error: what SB3's
    draw would have raised at the first such step, and what a trial's guard catches."""

    def collect_rollouts(self, *args: Any, **kwargs: Any) -> bool:
        collected = super().collect_rollouts(*args, **kwargs)
        if not np.isfinite(self.rollout_buffer.log_probs).all():
            raise RuntimeError(NAN_ROLLOUT)
        return collected


_flushing = 0  # flushed_denormals blocks open on this process's main thread


@contextmanager
def flushed_denormals(enabled: bool = True) -> Iterator[None]:
    """Within the block, denormal floats are read and written as zero (x86's FTZ and DAZ flags, via
    ``torch.set_flush_denormal``), as TensorFlow and XLA run their kernels; afterwards torch's
    default (blocks may nest; a flag the caller set itself is cleared at the end).

    The flags belong to the calling thread, so they apply only to a run with one intra-op thread
    (``torch.get_num_threads() == 1``, how ``make reproduce`` and the benches run): with more,
    torch's worker threads would keep denormals while the caller flushed them, and a result would
    depend on the thread count; there the block changes nothing. On that thread the flags also
    govern numpy and Python float arithmetic (the env's physics), whose float64 values never come
    near its denormals (below 2.2e-308). A denormal float32 is below 1.2e-38, so flushing it
    changes a result only where that result is itself about that small (the paper runs give
    identical episodes with and without: docs/speed.md).

    :param enabled: False leaves the arithmetic untouched (``algo.flush_denormal: false``).
    """
    global _flushing
    flushed = enabled and th.get_num_threads() == 1 and (_flushing > 0 or th.set_flush_denormal(True))
    _flushing += flushed
    try:
        yield
    finally:
        _flushing -= flushed
        if flushed and not _flushing:
            th.set_flush_denormal(False)


class FlushesDenormals(BaseAlgorithm):
    """Mixin for an SB3 algorithm class: its ``learn`` runs inside :func:`flushed_denormals`.

    Put it first among the bases (``class X(FlushesDenormals, DQN)``). It adds one keyword argument
    and changes nothing else the algorithm does.

    :param flush_denormal: train with denormal floats flushed to zero while ``learn`` runs (with one
        torch thread; see :func:`flushed_denormals`). Adam's and RMSprop's moments of weights whose
        gradient stays zero (dead ReLU units) decay into denormals, and every update over them then
        takes x86's slow path. False keeps torch's default arithmetic.
    """

    def __init__(self, *args: Any, flush_denormal: bool = True, **kwargs: Any) -> None:
        self.flush_denormal = flush_denormal
        super().__init__(*args, **kwargs)

    def learn(self, *args: Any, **kwargs: Any) -> Self:
        """The algorithm's own learn, with denormals flushed to zero while it runs (``flush_denormal``)."""
        with flushed_denormals(self.flush_denormal):
            return super().learn(*args, **kwargs)  # type: ignore[safe-super]
