"""Environments: the experiment's task (CartPole-v1 with the paper's reward shaping, or any other
discrete-action task as gymnasium registers it), single or vectorised for SB3."""

from __future__ import annotations

from functools import partial
from typing import Any, SupportsFloat

import gymnasium as gym
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecFrameStack, VecNormalize

from harness.config.experiment import Experiment
from harness.envs.pixels import FastPixelObservation, PixelObservation, RenderState, VecFastPixels


class TerminalReward(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Replace the reward of a terminating step by a constant; truncation keeps its reward.

    The paper gives -100 (DQN family) or 0 (PPO) when the pole falls or the cart leaves the track,
    and the usual +1 when the episode is cut at 500 steps.
    """

    def __init__(self, env: gym.Env[Any, Any], terminal_reward: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, terminal_reward=terminal_reward
        )  # env.spec rebuilds it
        gym.Wrapper.__init__(self, env)
        self.terminal_reward = float(terminal_reward)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated:
            reward = self.terminal_reward
        return obs, reward, terminated, truncated, info


def fast_pixels(config: Experiment) -> bool:
    """Pixel observations drawn by harness.envs.fast_render (``env.renderer: fast``)?"""
    return config.pixels and config.env.renderer == "fast"


def make_env(config: Experiment, render_mode: str | None = None, batched: bool = False) -> gym.Env[Any, Any]:
    """One environment as the experiment describes it (without Monitor; SB3 adds that outermost).

    Pixel experiments with ``env.renderer: pygame`` always render rgb_array frames: they are the
    observation. With ``fast`` the observation is computed from the state and ``render_mode`` stays
    the caller's; ``batched`` leaves the drawing to :class:`VecFastPixels` (see make_vec_env).
    """
    spec, fast = config.env, fast_pixels(config)
    env = gym.make(spec.id, render_mode="rgb_array" if spec.pixels and not fast else render_mode)
    if spec.terminal_reward is not None:
        env = TerminalReward(env, spec.terminal_reward)
    if fast:
        env = RenderState(env) if batched else FastPixelObservation(env, spec.downsample or 2)
    elif spec.pixels:
        env = PixelObservation(env, spec.downsample or 2)
    return env


def frame_stack(vec_env: VecEnv, config: Experiment) -> VecEnv:
    """SB3's VecFrameStack over the channel axis (oldest frame first), if the experiment stacks frames."""
    stack = config.env.frame_stack
    if stack == 1:
        return vec_env
    return VecFrameStack(vec_env, stack, channels_order="first" if config.pixels else None)


def make_vec_env(config: Experiment, seed: int) -> VecEnv:
    """SB3's ``make_vec_env`` over :func:`make_env`: Monitor outermost, so it records shaped rewards.

    With ``env.renderer: fast`` one :class:`VecFastPixels` call draws all envs' observations. With
    ``env.normalize``, SB3's VecNormalize (its defaults, the algorithm's gamma for the return's scale,
    as rl-zoo3 sets it) wraps them, under the frame stack as rl-zoo3 orders them.
    """
    fast = fast_pixels(config)
    vec_env: VecEnv = sb3_make_vec_env(
        partial(make_env, config, batched=fast), n_envs=config.env.n_envs, seed=seed, vec_env_cls=DummyVecEnv
    )
    if fast:
        vec_env = VecFastPixels(vec_env, config.env.downsample or 2)
    if config.env.normalize:
        vec_env = VecNormalize(vec_env, gamma=float(config.algo.get("gamma", 0.99)))
    return frame_stack(vec_env, config)
