"""The paper's DQN family: :class:`PaperDQN` and its policies, in SB3's per-algorithm layout."""

from custom_policies.dqn.dqn import PaperDQN
from custom_policies.dqn.losses import TARGET_MODES, keras_accuracy
from custom_policies.dqn.policies import DuelingQNetwork, PaperQNetwork, PaperQPolicy

__all__ = ["TARGET_MODES", "DuelingQNetwork", "PaperDQN", "PaperQNetwork", "PaperQPolicy", "keras_accuracy"]
