"""sb3-contrib's QR-DQN on the harness's lean path: :class:`LeanQRDQN`, in SB3's per-algorithm layout."""

from custom_policies.qrdqn.policies import LeanQRDQNPolicy
from custom_policies.qrdqn.qrdqn import LeanQRDQN

__all__ = ["LeanQRDQN", "LeanQRDQNPolicy"]
