"""Greedy CartPole episodes stepped side by side in arrays: gymnasium's own arithmetic, one call a step.

A test of 100 episodes at 500 steps is 50,000 env steps. Through gymnasium's wrappers each costs
about 20 us, so the env alone took about 1 s of a solved run's test, more than the batched forward
passes. :class:`CartPoleBatch` keeps the active episodes' states in one float64 array and steps them
all with the expressions of ``CartPoleEnv.step`` (gymnasium 1.x, Euler integration), operation for
operation, so every state, observation and episode length is the one the env itself gives:

- each episode is reset by a real ``CartPoleEnv`` with its seed, so its first state is gymnasium's;
- the products, sums and quotients are IEEE operations in the env's order, elementwise the same on an
  array as on the env's numpy scalars;
- cosine and sine are ``np.cos`` and ``np.sin`` of each angle as a numpy scalar, the env's own calls
  (an array call may take a SIMD path that rounds differently on some CPUs);
- an episode ends where the env's termination test or its ``TimeLimit`` ends it.

:func:`serves` says which environments qualify: CartPole itself under only wrappers that leave
observations and episode ends alone. Anything else (pixels, frame stacks, another env) is played by
the environment itself. tests/test_speed.py compares the two, state by state and episode by episode.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleEnv
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit

from harness.envs.fast_render import BinarisedRenderer
from harness.envs.make import TerminalReward

# Wrappers that change neither observations nor when an episode ends (TimeLimit's limit is read).
NEUTRAL_WRAPPERS = (TimeLimit, OrderEnforcing, PassiveEnvChecker, TerminalReward)


def serves(env: gym.Env[Any, Any]) -> int | None:
    """The step limit of ``env`` if :class:`CartPoleBatch` plays it exactly, else None.

    That is gymnasium's ``CartPoleEnv`` itself (not a subclass), Euler-integrated, with no render
    mode, under :data:`NEUTRAL_WRAPPERS` only, one of them a ``TimeLimit``.
    """
    limit: int | None = None
    while isinstance(env, gym.Wrapper):
        if type(env) not in NEUTRAL_WRAPPERS:
            return None
        if isinstance(env, TimeLimit):
            limit = env._max_episode_steps
        env = env.env
    if type(env) is not CartPoleEnv or env.kinematics_integrator != "euler" or env.render_mode is not None:
        return None
    return limit


class CartPoleBatch:
    """The active episodes of a greedy test: their indices, step counts and float64 states.

    :param env: an environment :func:`serves` accepts; it resets each episode (its constants are the
        physics') and is not stepped.
    :param limit: the ``TimeLimit`` that :func:`serves` read.
    """

    def __init__(self, env: gym.Env[Any, Any], limit: int) -> None:
        self.env, self.limit = env, limit
        self.physics: CartPoleEnv = env.unwrapped  # type: ignore[assignment]  # serves() checked it
        self.index = np.zeros(0, dtype=np.int64)
        self.steps = np.zeros(0, dtype=np.int64)
        self.state = np.zeros((0, 4), dtype=np.float64)

    def __len__(self) -> int:
        return len(self.index)

    def add(self, index: int, seed: int) -> None:
        """Start episode ``index``, reset with ``seed`` as the env resets itself."""
        self.env.reset(seed=seed)
        start = np.asarray(self.physics.state, dtype=np.float64)
        self.index = np.append(self.index, index)
        self.steps = np.append(self.steps, 0)
        self.state = np.concatenate([self.state, start[None]])

    def observations(self) -> np.ndarray:
        """The active episodes' observations, (n, 4) float32, as the env returns them."""
        return self.state.astype(np.float32)

    def step(self, actions: np.ndarray) -> list[tuple[int, int]]:
        """Play one action per active episode; returns ``(index, length)`` of those that ended."""
        actions = np.asarray(actions).reshape(-1)
        if len(actions) != len(self) or ((actions != 0) & (actions != 1)).any():
            raise ValueError(f"one action in {{0, 1}} per episode expected, got {actions!r}")
        p = self.physics
        x, x_dot, theta, theta_dot = self.state.T
        force = np.where(actions == 1, p.force_mag, -p.force_mag)
        costheta = np.array([np.cos(angle) for angle in theta], dtype=np.float64)
        sintheta = np.array([np.sin(angle) for angle in theta], dtype=np.float64)
        temp = (force + p.polemass_length * np.square(theta_dot) * sintheta) / p.total_mass
        thetaacc = (p.gravity * sintheta - costheta * temp) / (
            p.length * (4.0 / 3.0 - p.masspole * np.square(costheta) / p.total_mass)
        )
        xacc = temp - p.polemass_length * thetaacc * costheta / p.total_mass
        x = x + p.tau * x_dot
        x_dot = x_dot + p.tau * xacc
        theta = theta + p.tau * theta_dot
        theta_dot = theta_dot + p.tau * thetaacc
        self.state = np.stack([x, x_dot, theta, theta_dot], axis=1)
        self.steps = self.steps + 1
        terminated = (x < -p.x_threshold) | (x > p.x_threshold)
        terminated |= (theta < -p.theta_threshold_radians) | (theta > p.theta_threshold_radians)
        ended = terminated | (self.steps >= self.limit)
        if not ended.any():
            return []
        finished = [(int(i), int(n)) for i, n in zip(self.index[ended], self.steps[ended], strict=True)]
        keep = ~ended
        self.index, self.steps, self.state = self.index[keep], self.steps[keep], self.state[keep]
        return finished


class FramesBatch:
    """:class:`CartPoleBatch`'s episodes observed as fast-renderer frames, stacked as SB3 stacks them.

    Each active episode's frames come from one :class:`~harness.envs.fast_render.BinarisedRenderer` call
    over all the states (the frames :class:`~harness.envs.pixels.FastPixelObservation` draws from each env's
    state), and its stack is what ``VecFrameStack`` over that env's own ``DummyVecEnv`` holds: zeros and
    the first frame at reset, then the oldest frame dropped and the newest appended each step, on the
    channel axis. So the observations, and a batch's rows and their order, are those of
    ``run_episodes``' one-env-per-episode path (tests/test_cartpole_batch.py).

    :param batch: the episodes' states, stepped as the env steps them.
    :param draw: the renderer: ``(n, 4)`` float64 states -> ``(n, 1, H, W)`` uint8 frames.
    :param stack: frames per observation (``env.frame_stack``).
    """

    def __init__(self, batch: CartPoleBatch, draw: BinarisedRenderer, stack: int) -> None:
        self.batch, self.draw = batch, draw
        _, rows, cols = draw.shape
        self.frames = np.zeros((0, stack, rows, cols), dtype=np.uint8)

    def __len__(self) -> int:
        return len(self.batch)

    def add(self, index: int, seed: int) -> None:
        """Start episode ``index``, reset with ``seed``; its stack is zeros and its first frame."""
        self.batch.add(index, seed)
        stack = np.zeros((1, *self.frames.shape[1:]), dtype=np.uint8)
        stack[:, -1:] = self.draw(self.batch.state[-1:])
        self.frames = np.concatenate([self.frames, stack])

    def observations(self) -> np.ndarray:
        """The active episodes' stacked frames, (n, stack, H, W) uint8, oldest frame first."""
        return self.frames

    def step(self, actions: np.ndarray) -> list[tuple[int, int]]:
        """Play one action per active episode; returns ``(index, length)`` of those that ended."""
        before = self.batch.index
        finished = self.batch.step(actions)
        kept = np.isin(before, self.batch.index)
        self.frames = np.concatenate([self.frames[kept, 1:], self.draw(self.batch.state)], axis=1)
        return finished
