"""The fast renderer (env.renderer: fast) against gymnasium's pygame frames, on real CartPole."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from harness.config.experiment import dump_run_config, load_experiment
from harness.core.errors import HarnessError
from harness.envs.make import make_env, make_vec_env
from harness.envs.pixels import FastPixelObservation, PixelObservation, VecFastPixels

AGREEMENT = 0.999  # the bar; anti-aliased edge pixels are the only mismatches it allows
X_MAX, THETA_MAX = 2.4, 0.2095  # the non-terminal box
# Walls, the angle limit and exact zeros: the clipped-edge and snapped-rotation paths.
SPECIAL = [
    (0.0, 0.0),
    (0.0, 1e-9),
    (2.39, 0.2),
    (-2.39, -0.2),
    (2.399, -0.2094),
    (-2.399, 0.2094),
    (1.0, 0.2094),
]


def random_states(count: int, seed: int) -> np.ndarray:
    """``count`` random (x, x_dot, theta, theta_dot) in the non-terminal box, then SPECIAL."""
    rng = np.random.default_rng(seed)
    x, theta = rng.uniform(-X_MAX, X_MAX, count), rng.uniform(-THETA_MAX, THETA_MAX, count)
    states = np.stack([x, rng.normal(size=count), theta, rng.normal(size=count)], 1)
    special = [(x, 0.0, theta, 0.0) for x, theta in SPECIAL]
    return np.concatenate([states, special])


def pygame_observations(states: np.ndarray, downsample: int) -> np.ndarray:
    """PixelObservation's observation of each state: render() with pygame, crop, sample, binarise."""
    env = PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"), downsample)
    env.reset(seed=0)
    frames = []
    for state in states:
        env.unwrapped.state = state
        frames.append(env.observation(None))
    env.close()
    return np.stack(frames)


def agreement(fast: np.ndarray, reference: np.ndarray) -> float:
    assert fast.shape == reference.shape and fast.dtype == reference.dtype == np.uint8
    return float((fast == reference).mean())


@pytest.mark.parametrize("downsample", [2, 4, 8])
def test_random_states_match_pygame(downsample):
    states = random_states(500, seed=downsample)
    reference = pygame_observations(states, downsample)
    env = FastPixelObservation(gym.make("CartPole-v1"), downsample)
    fast = env.renderer(states)  # one batched call (500 states: several chunks)
    assert agreement(fast, reference) >= AGREEMENT, f"{int((fast != reference).sum())} pixels differ"
    assert (fast == 0).any(axis=(1, 2, 3)).all() and (fast == 1).any(axis=(1, 2, 3)).all()
    one = env.renderer(states[7])  # one state at a time gives the same frame
    np.testing.assert_array_equal(one[0], fast[7])
    assert (
        env.observation_space
        == PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"), downsample).observation_space
    )


@pytest.mark.parametrize("downsample", [2, 4, 8])
def test_real_trajectories_match_pygame(downsample):
    """The same seeds and actions through both wrappers: every observation agrees, pygame untouched."""
    pygame_env = PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"), downsample)
    fast_env = FastPixelObservation(gym.make("CartPole-v1"), downsample)  # render_mode None
    rng, steps, same, total = np.random.default_rng(downsample), 0, 0, 0
    for episode in range(3):
        expected, _ = pygame_env.reset(seed=episode)
        got, _ = fast_env.reset(seed=episode)
        done = False
        while not done:
            same, total = same + int((got == expected).sum()), total + got.size
            action = int(rng.integers(2))
            expected, _, terminated, truncated, _ = pygame_env.step(action)
            got, _, fast_terminated, fast_truncated, _ = fast_env.step(action)
            assert (terminated, truncated) == (fast_terminated, fast_truncated)
            done, steps = terminated or truncated, steps + 1
        same, total = same + int((got == expected).sum()), total + got.size  # the terminal frame
    assert steps > 20 and same / total >= AGREEMENT
    assert fast_env.unwrapped.screen is None  # no frame was ever drawn for the fast observations
    pygame_env.close()


def test_vec_env_with_frame_stack_and_envs_matches_pygame():
    """cnn-dqn-stack (4 envs, 4 stacked 60x150 frames) with both renderers: the same observations,
    terminal observations included, from one batched draw per step."""
    fast_config = load_experiment("cnn-dqn-stack", ["env.renderer=fast"])
    fast, slow = make_vec_env(fast_config, seed=3), make_vec_env(load_experiment("cnn-dqn-stack"), seed=3)
    assert fast.observation_space == slow.observation_space and fast.observation_space.shape == (4, 60, 150)
    assert isinstance(fast.venv, VecFastPixels) and fast.num_envs == 4
    obs, expected = fast.reset(), slow.reset()
    same, total, ended = int((obs == expected).sum()), obs.size, 0
    rng = np.random.default_rng(0)
    for _ in range(40):
        actions = rng.integers(2, size=4)
        (obs, rewards, dones, infos), (expected, slow_rewards, slow_dones, slow_infos) = (
            fast.step(actions),
            slow.step(actions),
        )
        np.testing.assert_array_equal(rewards, slow_rewards)
        np.testing.assert_array_equal(dones, slow_dones)
        same, total = same + int((obs == expected).sum()), total + obs.size
        for info, slow_info in zip(infos, slow_infos, strict=True):
            if "terminal_observation" in info:
                terminal, slow_terminal = info["terminal_observation"], slow_info["terminal_observation"]
                assert terminal.shape == slow_terminal.shape == (4, 60, 150) and terminal.dtype == np.uint8
                same, total, ended = (
                    same + int((terminal == slow_terminal).sum()),
                    total + terminal.size,
                    ended + 1,
                )
    assert ended >= 2 and same / total >= AGREEMENT
    assert not obs[:, -1].all() and obs[:, -1].any()  # the newest frame shows cart and pole


def test_renderer_setting_is_validated_and_recorded():
    config = load_experiment("cnn-dqn", ["env.renderer=fast"])
    assert config.env.renderer == "fast" and load_experiment("cnn-dqn").env.renderer == "pygame"
    assert "renderer: fast" in dump_run_config(config, seed=0)
    assert "renderer: pygame" in dump_run_config(load_experiment("dqn-initial"), seed=0)
    env = make_env(config)
    assert isinstance(env, FastPixelObservation) and env.render_mode is None
    gymnasium_check_env(make_env(config))
    sb3_check_env(make_env(config))
    assert type(make_env(config).spec.make()) is FastPixelObservation  # rebuilt from env.spec
    with pytest.raises(HarnessError, match="env.renderer must be one of pygame, fast"):
        load_experiment("cnn-dqn", ["env.renderer=opengl"])
    with pytest.raises(
        HarnessError, match="env.renderer fast draws pixels; it needs env.observation: pixels"
    ):
        load_experiment("dqn-initial", ["env.renderer=fast"])
