"""Pixel observations (SPEC.md, "Pixel observations"): the rendered frame, cropped, downsampled, binarised.

Two renderers give the same observation: :class:`PixelObservation` (``env.renderer: pygame``)
binarises gymnasium's ``render()``; :class:`FastPixelObservation` and the batched
:class:`VecFastPixels` (``env.renderer: fast``) compute it from the state with
:mod:`harness.envs.fast_render`, without drawing a frame or touching pygame.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control.cartpole import CartPoleEnv
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from harness.envs.fast_render import BinarisedRenderer, Geometry, renderer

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


def _cartpole(env: gym.Env[Any, Any]) -> CartPoleEnv:
    cartpole = env.unwrapped
    assert isinstance(cartpole, CartPoleEnv), "the frame geometry is CartPole's"
    return cartpole


class FastPixelObservation(gym.ObservationWrapper[Any, Any, Any], gym.utils.RecordConstructorArgs):
    """PixelObservation's observation, computed from the env's state by :mod:`harness.envs.fast_render`.

    The same space and values as :class:`PixelObservation` (tests/test_fast_render.py), but no frame
    is drawn: any ``render_mode`` works and with None pygame is never imported. ``render()`` is the
    wrapped env's own (an ``rgb_array`` env still films videos).
    """

    def __init__(self, env: gym.Env[Any, Any], downsample: int = 2, crop_top: int = CROP_TOP) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, downsample=downsample, crop_top=crop_top)
        gym.ObservationWrapper.__init__(self, env)
        self.downsample, self.crop_top = int(downsample), int(crop_top)
        self.cartpole = _cartpole(env)
        self.renderer: BinarisedRenderer = renderer(
            self.downsample, self.crop_top, Geometry.of(self.cartpole)
        )
        self.observation_space = spaces.Box(0, 1, self.renderer.shape, np.uint8)

    def observation(self, observation: Any) -> np.ndarray[Any, Any]:
        return self.renderer(np.asarray(self.cartpole.state))[0]


class RenderState(gym.ObservationWrapper[Any, Any, Any], gym.utils.RecordConstructorArgs):
    """The observation is the env's exact float64 state (CartPole observes float32), for
    :class:`VecFastPixels` to draw all envs' frames in one call."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self.cartpole = _cartpole(env)
        self.observation_space = spaces.Box(-np.inf, np.inf, (4,), np.float64)

    def observation(self, observation: Any) -> np.ndarray[Any, Any]:
        return np.array(self.cartpole.state, dtype=np.float64)


class VecFastPixels(VecEnvWrapper):
    """Every env's pixel observation in one :class:`~harness.envs.fast_render.BinarisedRenderer` call.

    The envs underneath end in :class:`RenderState`; the terminal observations SB3 keeps in
    ``infos`` are drawn in the same call, so each equals what :class:`FastPixelObservation` gives.

    :param venv: envs whose observations are CartPole states (:class:`RenderState`)
    :param downsample: keep every N-th row and column
    :param crop_top: rows dropped at the top of the frame
    """

    def __init__(self, venv: VecEnv, downsample: int = 2, crop_top: int = CROP_TOP) -> None:
        cartpole = venv.get_attr("unwrapped", indices=[0])[0]
        self.renderer = renderer(int(downsample), int(crop_top), Geometry.of(cartpole))
        super().__init__(venv, observation_space=spaces.Box(0, 1, self.renderer.shape, np.uint8))

    def reset(self) -> VecEnvObs:
        states = self.venv.reset()
        assert isinstance(states, np.ndarray), "RenderState observes arrays"
        return self.renderer(states)

    def step_wait(self) -> VecEnvStepReturn:
        states, rewards, dones, infos = self.venv.step_wait()
        assert isinstance(states, np.ndarray), "RenderState observes arrays"
        ended = [i for i, info in enumerate(infos) if "terminal_observation" in info]
        frames = self.renderer(
            np.concatenate([states, *[infos[i]["terminal_observation"][None] for i in ended]])
        )
        for row, i in enumerate(ended, start=len(states)):
            infos[i]["terminal_observation"] = frames[row]
        return frames[: len(states)], rewards, dones, infos
