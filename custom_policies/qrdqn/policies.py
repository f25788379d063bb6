"""sb3-contrib's QR-DQN policy without SB3's per-call work: mode switches and ``predict``'s checks."""

from __future__ import annotations

from sb3_contrib.qrdqn.policies import QRDQNPolicy

from custom_policies.speed.greedy import greedy_actions
from custom_policies.speed.lean import GreedyActions, ShortGreedyPredict, SkipsRedundantModeSwitch


class LeanQRDQNPolicy(ShortGreedyPredict, SkipsRedundantModeSwitch, QRDQNPolicy):
    """sb3-contrib's ``QRDQNPolicy`` (``MlpPolicy``), the same networks and arithmetic; mode
    switches that change nothing are skipped and ``predict`` of a batch takes a short path
    (:mod:`custom_policies.speed.lean`). SB3's off-policy loop calls both at every env step."""

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)

    def short_greedy(self) -> GreedyActions | None:
        """QuantileNetwork._predict's arithmetic without module dispatch (argmax of the mean
        quantile), for a plain dense ReLU quantile network (:mod:`custom_policies.speed.greedy`)."""
        return greedy_actions(self)
