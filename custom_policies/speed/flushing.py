"""SB3's DQN and sb3-contrib's QR-DQN as they are, with :class:`~custom_policies.speed.lean.FlushesDenormals`.

Each is its algorithm's own code, whose ``learn`` runs with denormal floats flushed to zero
(``algo.flush_denormal``, default true; false is torch's default arithmetic). The zoo DQNs' Adam
spent a fifth of their training on denormal moments of dead ReLU units, and their episodes are the
same either way (docs/speed.md). The harness's lean classes derive from them: PaperDQN (which
method sb3-dqn runs with SB3's settings) from :class:`FlushingDQN`, LeanQRDQN (method qrdqn) from
:class:`FlushingQRDQN`; the tests train these two as the reference for those. The actor-critic
methods keep torch's default: their tanh networks gained nothing measurable.

Gain 1.00-1.01 on the whole dqn-zoo and qrdqn-zoo runs on an AVX2 AMD CPU (the table in
:mod:`custom_policies.speed`); off: ``algo.flush_denormal: false``.
"""

from __future__ import annotations

from sb3_contrib import QRDQN
from stable_baselines3 import DQN

from custom_policies.speed.lean import FlushesDenormals


class FlushingDQN(FlushesDenormals, DQN):
    """Stable-Baselines3's DQN; ``learn`` with denormals flushed (``flush_denormal``)."""


class FlushingQRDQN(FlushesDenormals, QRDQN):
    """sb3-contrib's QR-DQN; ``learn`` with denormals flushed (``flush_denormal``)."""
