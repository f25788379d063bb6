"""SB3's and sb3-contrib's algorithms as they are, with :class:`~custom_policies.lean.FlushesDenormals`.

The harness's SB3 rows (sb3-dqn, qrdqn, sb3-ppo, trpo) run these classes: each is its algorithm's own
code, whose ``learn`` runs with denormal floats flushed to zero (``algo.flush_denormal``, default
true; false is torch's default arithmetic). On this project's 2-core CPUs the zoo DQNs' Adam spent
most of its time on denormal moments; the 5-seed matrix gives the same episodes either way
(README "Speed").
"""

from __future__ import annotations

from sb3_contrib import QRDQN, TRPO
from stable_baselines3 import DQN, PPO

from custom_policies.lean import FlushesDenormals


class FlushingDQN(FlushesDenormals, DQN):
    """Stable-Baselines3's DQN; ``learn`` with denormals flushed (``flush_denormal``)."""


class FlushingPPO(FlushesDenormals, PPO):
    """Stable-Baselines3's PPO; ``learn`` with denormals flushed (``flush_denormal``)."""


class FlushingQRDQN(FlushesDenormals, QRDQN):
    """sb3-contrib's QR-DQN; ``learn`` with denormals flushed (``flush_denormal``)."""


class FlushingTRPO(FlushesDenormals, TRPO):
    """sb3-contrib's TRPO; ``learn`` with denormals flushed (``flush_denormal``)."""
