"""CartPoleBatch (harness.envs.cartpole_batch): greedy test episodes stepped in arrays, as gymnasium's env."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from harness.config.experiment import load_experiment
from harness.envs.cartpole_batch import CartPoleBatch, FramesBatch, serves
from harness.envs.episodes import _OneByOne, _players
from harness.envs.make import make_env
from harness.execution.reproduce import ReproduceSettings, matrix


def test_one_array_step_is_the_envs_step_bit_for_bit():
    """20,000 states across and beyond the non-terminal box, each stepped by the env and in one
    array: the same float64 states, float32 observations and terminations."""
    rng = np.random.default_rng(0)
    n = 20_000
    bound = np.array([2.6, 3.0, 0.23, 3.5])  # past the thresholds (2.4, 0.2095): some terminate
    states = rng.uniform(-bound, bound, size=(n, 4))
    states[:100] = 0.0  # exact zeros: sin and cos at 0, signed zeros
    states[100:200] *= 1e-30  # tiny angles and speeds
    actions = rng.integers(0, 2, size=n)
    env = gym.make("CartPole-v1")
    env.reset(seed=0)
    expected_state, expected_obs, expected_end = [], [], []
    for state, action in zip(states, actions, strict=True):
        env.unwrapped.state, env.unwrapped.steps_beyond_terminated = state.copy(), None
        obs, _, terminated, _, _ = env.unwrapped.step(int(action))
        expected_state.append(env.unwrapped.state)
        expected_obs.append(obs)
        expected_end.append(terminated)
    batch = CartPoleBatch(make_env(load_experiment("ppo")), limit=500)
    batch.index, batch.steps, batch.state = np.arange(n), np.zeros(n, dtype=np.int64), states.copy()
    finished = batch.step(actions)
    ended = np.array(expected_end)
    assert 0 < ended.sum() < n
    assert [index for index, _ in finished] == list(np.flatnonzero(ended))
    assert batch.state.tobytes() == np.array(expected_state)[~ended].tobytes()
    assert batch.observations().tobytes() == np.array(expected_obs)[~ended].tobytes()
    with pytest.raises(ValueError, match="one action in"):
        batch.step(np.full(len(batch), 2))


def _controller(obs: np.ndarray) -> np.ndarray:
    """A fixed linear policy: some episodes reach the 500-step limit, others fall at many lengths."""
    return (obs @ np.array([0.0, -0.5, 1.0, 0.05], dtype=np.float32) > 0).astype(np.int64)


def _play(players, seeds: list[int], batch: int) -> list[int]:
    pending, scores = list(enumerate(seeds))[::-1], {}
    while pending or len(players):
        while pending and len(players) < batch:
            players.add(*pending.pop())
        scores.update(players.step(_controller(players.observations())))
    return [scores[index] for index in range(len(seeds))]


@pytest.mark.parametrize("experiment", ["dqn-initial", "ppo"])
def test_episodes_in_arrays_are_each_envs_own(experiment):
    """The same episode lengths, seed by seed, as each seed's own env (with the experiment's reward
    wrapper and TimeLimit), 25 side by side or one at a time."""
    config = load_experiment(experiment)
    assert isinstance(_players(config, None), CartPoleBatch)
    seeds = list(range(1_000_000, 1_000_060))
    reference = _play(_OneByOne(config, None), seeds, 1)
    assert 500 in reference and len(set(reference)) > 10
    for batch in (1, 25):
        assert _play(_players(config, None), seeds, batch) == reference


def test_every_state_row_of_the_matrix_is_played_in_arrays():
    """The fast path engages for every state experiment `make reproduce` runs, and for no pygame-pixel or
    frame-stacked state one, nor for a filmed test; fast-renderer frames are played as FramesBatch."""
    state_rows = {job.experiment for job in matrix(ReproduceSettings(pixel_seeds=0))}
    assert len(state_rows) >= 15
    for name in state_rows:
        config = load_experiment(name)
        assert serves(make_env(config)) == 500, name
    assert isinstance(_players(load_experiment("ppo"), video_dir=Path("videos")), _OneByOne)
    assert isinstance(_players(load_experiment("pixel-ppo"), None), FramesBatch)
    assert isinstance(_players(load_experiment("pixel-ppo", ["test.batch=1"]), None), _OneByOne)
    for name in ("cnn-dqn", "cnn-dqn-stack"):  # pygame frames
        assert isinstance(_players(load_experiment(name), None), _OneByOne)
    assert serves(gym.make("CartPole-v1", render_mode="rgb_array")) is None
    assert serves(gym.make("Acrobot-v1")) is None


def _pixel_controller(frames: np.ndarray) -> np.ndarray:
    """A fixed policy of the newest 30 x 75 frame: push towards the side the pole leans to (its drawn
    pixels in rows 0-13 against the cart's in rows 15-20), so episodes end at many lengths."""
    drawn = 1 - frames[:, -1].astype(np.float64)
    columns = np.arange(drawn.shape[-1])

    def centre(rows: np.ndarray) -> np.ndarray:
        return (rows.sum(axis=1) @ columns) / np.maximum(rows.sum(axis=(1, 2)), 1)

    return (centre(drawn[:, :14]) > centre(drawn[:, 15:21])).astype(np.int64)


def test_fast_renderer_frames_in_arrays_are_each_envs_own_stacks():
    """pixel-ppo's test in arrays: every observation, stacked frames included, equals the one its
    own env (FastPixelObservation under SB3's DummyVecEnv and VecFrameStack) gives, step by step,
    with episodes ending and new ones taking their places; and the episode lengths are the same."""
    config = load_experiment("pixel-ppo")
    seeds = list(range(1_000_000, 1_000_012))
    one, batch = _OneByOne(config, None), _players(config, None)
    assert isinstance(batch, FramesBatch)
    pending, scores = list(enumerate(seeds))[::-1], {}
    while pending or len(one):
        while pending and len(one) < 5:
            index, seed = pending.pop()
            one.add(index, seed)
            batch.add(index, seed)
        frames = batch.observations()
        assert frames.dtype == np.uint8 and frames.tobytes() == one.observations().tobytes()
        actions = _pixel_controller(frames)
        ended = one.step(actions)
        assert batch.step(actions) == ended
        scores.update(ended)
    lengths = [scores[index] for index in range(len(seeds))]
    assert len(set(lengths)) > 3 and max(lengths) > 50, lengths
