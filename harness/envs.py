"""Environments: CartPole-v1 with the paper's reward shaping, single or vectorised for SB3."""

from __future__ import annotations

from functools import partial
from typing import Any, SupportsFloat

import gymnasium as gym
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecFrameStack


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


def make_env(config: dict[str, Any], render_mode: str | None = None) -> gym.Env:
    """One environment as the experiment describes it (without Monitor; SB3 adds that outermost)."""
    env_config = config["env"]
    env = gym.make(env_config["id"], render_mode=render_mode)
    if env_config.get("terminal_reward") is not None:
        env = TerminalReward(env, env_config["terminal_reward"])
    return env


def make_vec_env(config: dict[str, Any], seed: int) -> VecEnv:
    """SB3's ``make_vec_env`` over :func:`make_env`: Monitor outermost, so it records shaped rewards."""
    env_config = config["env"]
    vec_env = sb3_make_vec_env(
        partial(make_env, config), n_envs=env_config["n_envs"], seed=seed, vec_env_cls=DummyVecEnv
    )
    if env_config["frame_stack"] > 1:
        vec_env = VecFrameStack(vec_env, env_config["frame_stack"])
    return vec_env
