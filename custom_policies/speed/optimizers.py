"""Which optimizer class an algorithm runs: the flat ones in place of torch's, and torch's own step
for torch.compile. ``HARNESS_SPEED_OFF=flat`` gives torch's classes throughout."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import torch as th

from custom_policies import speed
from custom_policies.speed.adam import FlatAdam
from custom_policies.speed.rmsprop import ChunkedRMSprop


def flat_counterpart(optimizer_class: type[th.optim.Optimizer]) -> type[th.optim.Optimizer]:
    """:class:`FlatAdam` for torch's Adam, else the class itself: what every algorithm the harness
    builds runs. The harness's own (PaperDQN, PaperPPO) keep their gradients in place; SB3's and
    sb3-contrib's drop them at each ``zero_grad()``, and FlatAdam copies the fresh ones into its
    gradient buffer (one call) before its update: the same bits as torch's Adam either way.

    With ``flat`` off (:mod:`custom_policies.speed`) torch's own classes: Adam for FlatAdam and
    torch's, RMSprop for :class:`ChunkedRMSprop` (the YAML's ``rmsprop``).
    """
    if not speed.enabled("flat"):
        torchs: dict[type[th.optim.Optimizer], type[th.optim.Optimizer]] = {
            FlatAdam: th.optim.Adam,
            ChunkedRMSprop: th.optim.RMSprop,
        }
        return torchs.get(optimizer_class, optimizer_class)
    return FlatAdam if optimizer_class is th.optim.Adam else optimizer_class


def optimizer_options(optimizer_class: type[th.optim.Optimizer], options: dict[str, Any]) -> dict[str, Any]:
    """``options`` for ``optimizer_class``: ChunkedRMSprop's own ``fuse_large`` left out where torch's
    RMSprop runs in its place (``flat`` off), the rest as given."""
    if optimizer_class is th.optim.RMSprop and "fuse_large" in options:
        return {key: value for key, value in options.items() if key != "fuse_large"}
    return options


def compilable_step(optimizer: th.optim.Optimizer) -> Callable[[], Any]:
    """The update to hand to torch.compile: torch's own ``step`` (ChunkedRMSprop's chunks undone).

    Compiled, torch's RMSprop fuses into one pass per parameter with no temporaries, which is what
    the chunks buy in eager mode; the chunked loop's views and ``out=`` buffers would only give
    Dynamo more to trace.
    """
    if isinstance(optimizer, ChunkedRMSprop):
        return functools.partial(th.optim.RMSprop.step, optimizer)
    return optimizer.step
