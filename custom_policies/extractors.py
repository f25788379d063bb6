"""Features extractors for pixel observations: the paper's CNN (SB3's NatureCNN serves the others)."""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class PaperCNN(BaseFeaturesExtractor):
    """The paper's convolutional trunk: conv 64 3x3, maxpool 2, conv 128 3x3, maxpool 2, flatten.

    On a 1x120x300 frame that flattens to 128 x 28 x 73 = 261,632 features; the Q-network's
    ``net_arch`` [512, 64] and its 2 outputs complete the paper's 134,063,554-parameter network.
    Each ReLU runs after its max-pool rather than before: max and ReLU commute (both are monotone),
    so outputs and gradients are the same, and the ReLU touches a quarter of the activations.
    """

    def __init__(self, observation_space: spaces.Box) -> None:
        channels = observation_space.shape[0]
        cnn = nn.Sequential(
            nn.Conv2d(channels, 64, kernel_size=3, stride=1),
            nn.MaxPool2d(2, 2),
            nn.ReLU(),
            nn.Conv2d(64, 128, kernel_size=3, stride=1),
            nn.MaxPool2d(2, 2),
            nn.ReLU(),
            nn.Flatten(),
        )
        with th.no_grad():
            features_dim = cnn(th.zeros(1, *observation_space.shape)).shape[1]
        super().__init__(observation_space, features_dim)
        self.cnn = cnn

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.cnn(observations)
