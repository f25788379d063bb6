"""Pixel observations (SPEC.md, "Pixel observations"): the rendered frame, cropped, downsampled, binarised."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control.cartpole import CartPoleEnv

CROP_TOP = 160  # rows above the cart's track carry no information (SPEC.md step 2)


def binarise(frame: np.ndarray) -> np.ndarray:
    """1 where an RGB pixel is pure white, else 0, as uint8: one bitwise AND chain, no channel reduction.

    ``(R & G & B) == 255`` holds exactly when all three are 255; it costs about a twentieth of
    ``np.all(frame == 255, axis=-1)``.
    """
    return ((frame[..., 0] & frame[..., 1] & frame[..., 2]) == 255).view(np.uint8)


class PixelObservation(gym.ObservationWrapper[Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Replace the observation by ``env.render()``: drop the top rows, keep every ``downsample``-th
    row and column, binarise (white 1, anything else 0).

    The observation is channel-first uint8 of shape (1, H, W) as SB3's CNN policies expect (with
    ``normalize_images=False``: the values are 0 and 1, not 0..255). ``downsample`` 2 gives the
    paper's 120 x 300; 4 gives 60 x 150 from the same binarised frame's every other pixel.
    Dynamics, termination and rewards are the wrapped env's.
    """

    def __init__(self, env: gym.Env, downsample: int = 2, crop_top: int = CROP_TOP) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, downsample=downsample, crop_top=crop_top)
        gym.ObservationWrapper.__init__(self, env)
        if env.render_mode != "rgb_array":
            raise ValueError(f"PixelObservation needs render_mode='rgb_array', got {env.render_mode!r}")
        self.downsample, self.crop_top = int(downsample), int(crop_top)
        self.metadata = {**env.metadata, "render_modes": ["rgb_array"]}  # the frames are the observation
        cartpole = env.unwrapped
        assert isinstance(cartpole, CartPoleEnv), "the frame geometry is CartPole's"
        height, width = cartpole.screen_height, cartpole.screen_width
        shape = (1, len(range(crop_top, height, downsample)), len(range(0, width, downsample)))
        self.observation_space = spaces.Box(0, 1, shape, np.uint8)

    def observation(self, observation: Any) -> np.ndarray[Any, Any]:
        frame = self.env.render()
        assert isinstance(frame, np.ndarray), "render_mode rgb_array gives one frame"
        step = self.downsample
        return binarise(frame[self.crop_top :: step, ::step])[np.newaxis]
