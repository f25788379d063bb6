"""Environments: CartPole-v1 with the paper's reward shaping, single or vectorised for SB3."""

from __future__ import annotations

from functools import partial
from typing import Any, SupportsFloat

import gymnasium as gym
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecFrameStack

from harness.pixels import PixelObservation


class TerminalReward(gym.Wrapper):
    """Replace the reward of a terminating step by a constant; truncation keeps its reward.

    The paper gives -100 (DQN family) or 0 (PPO) when the pole falls or the cart leaves the track,
    and the usual +1 when the episode is cut at 500 steps.
    """

    def __init__(self, env: gym.Env, terminal_reward: float) -> None:
        super().__init__(env)
        self.terminal_reward = float(terminal_reward)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated:
            reward = self.terminal_reward
        return obs, reward, terminated, truncated, info


def is_pixel(config: dict[str, Any]) -> bool:
    return config["env"].get("observation") == "pixels"


def make_env(config: dict[str, Any], render_mode: str | None = None) -> gym.Env:
    """One environment as the experiment describes it (without Monitor; SB3 adds that outermost).

    Pixel experiments always render rgb_array frames: they are the observation.
    """
    env_config = config["env"]
    pixels = is_pixel(config)
    env = gym.make(env_config["id"], render_mode="rgb_array" if pixels else render_mode)
    if env_config.get("terminal_reward") is not None:
        env = TerminalReward(env, env_config["terminal_reward"])
    if pixels:
        env = PixelObservation(env, env_config["downsample"])
    return env


def frame_stack(vec_env: VecEnv, config: dict[str, Any]) -> VecEnv:
    """SB3's VecFrameStack over the channel axis (oldest frame first), if the experiment stacks frames."""
    stack = config["env"]["frame_stack"]
    if stack == 1:
        return vec_env
    return VecFrameStack(vec_env, stack, channels_order="first" if is_pixel(config) else None)


def make_vec_env(config: dict[str, Any], seed: int) -> VecEnv:
    """SB3's ``make_vec_env`` over :func:`make_env`: Monitor outermost, so it records shaped rewards."""
    env_config = config["env"]
    vec_env = sb3_make_vec_env(
        partial(make_env, config), n_envs=env_config["n_envs"], seed=seed, vec_env_cls=DummyVecEnv
    )
    return frame_stack(vec_env, config)
