"""Greedy episodes on held-out reset seeds: the test protocol, and periodic evaluation during training."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.wrappers import RecordVideo
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from custom_policies.speed.greedy import greedy_paths, sure_argmax
from harness.config.experiment import Experiment
from harness.core.tasks import PAPER_TASK
from harness.envs.cartpole_batch import CartPoleBatch, FramesBatch, serves
from harness.envs.make import fast_pixels, frame_stack, make_env
from harness.envs.normalize import ObservationStats
from harness.envs.pixels import FastPixelObservation

TEST_SEED_BASE = 1_000_000  # final test episodes (harness.evaluate)
EVAL_SEED_BASE = 2_000_000  # periodic evaluations during training and tuning, disjoint from the test's
# A trial's score of the policy its run ends with (harness.tuning.study, objective: final): disjoint from the
# periodic evaluations that chose that policy (keep_best) and from the test's.
SELECTION_SEED_BASE = 3_000_000
MAX_TRAIN_SEED = TEST_SEED_BASE - 1
# Training seeds (torch, env) of tuning: trials and the validation stage, disjoint from each other and
# from the seeds `make reproduce` trains (0 .. --seeds - 1).
TRIAL_SEED_BASE = 100_000
VALIDATION_SEED_BASE = 200_000


def held_out_seeds(episodes: int, base: int = TEST_SEED_BASE) -> list[int]:
    """One reset seed per episode, the same for every run, disjoint from the training seeds."""
    return [base + i for i in range(episodes)]


def _episode_env(config: Experiment, video_dir: Path | None) -> gym.Env[Any, Any]:
    if video_dir is None:
        return make_env(config)
    env = make_env(config, render_mode="rgb_array")
    return RecordVideo(env, str(video_dir), episode_trigger=lambda episode: episode == 0, name_prefix="test")


def greedy_predictor(
    model: BaseAlgorithm, normalize: ObservationStats | None = None
) -> Callable[[np.ndarray], np.ndarray]:
    """Observations (batch, ...) -> greedy actions (batch,): ``model.predict(obs, deterministic=True)``
    of each row alone, bit for bit; on :func:`~custom_policies.speed.greedy.greedy_actions`'s short path
    where the policy has one (SB3's DQN, QR-DQN, PPO and TRPO MLPs: a few times faster a call).

    Where :func:`~custom_policies.speed.greedy.greedy_scores` has the policy's scores, a batch takes one
    forward pass, and only the rows whose argmax is not sure
    (:func:`~custom_policies.speed.greedy.sure_argmax`,
    near-ties) are decided again alone, so a batch's actions are those of its rows one at a time.
    Elsewhere (a CNN) a batch is one ``predict``, which may round a near-tie differently. With
    ``normalize`` (a run trained under VecNormalize) the observations are normalised first.
    """
    lean, scores = greedy_paths(model.policy)
    device = model.policy.device
    if normalize is not None:
        raw = _predictor(model, lean, scores, device)
        return lambda obs: raw(normalize(obs))
    return _predictor(model, lean, scores, device)


def _predictor(
    model: BaseAlgorithm, lean: Any, scores: Any, device: th.device
) -> Callable[[np.ndarray], np.ndarray]:
    def one(obs: np.ndarray) -> np.ndarray:
        if lean is None:
            return model.predict(obs, deterministic=True)[0]
        with th.inference_mode():
            return lean(th.as_tensor(obs, device=device)).cpu().numpy()

    if scores is None:
        return one

    def batched(obs: np.ndarray) -> np.ndarray:
        if len(obs) == 1:
            return one(obs)
        with th.inference_mode():
            argmax, unsure = sure_argmax(scores(th.as_tensor(obs, device=device)))
        actions = argmax.cpu().numpy()
        for row in unsure:
            actions[row] = one(obs[row : row + 1])[0]
        return actions

    return batched


def run_episodes(
    model: BaseAlgorithm,
    config: Experiment,
    seeds: list[int],
    video_dir: Path | None = None,
    arrays: bool = True,
    normalize: ObservationStats | None = None,
) -> list[int] | list[float]:
    """Scores of greedy episodes (argmax Q / most probable action), one per seed: on CartPole the
    episode lengths, on any other task the episode returns (harness.core.tasks).

    ``test.batch`` episodes are played at once: each in its own environment exactly as alone (reset
    with its seed, its own frame stack), their observations stacked into one ``predict`` a step, and a
    finished episode's place taken by the next seed. The environments' frames are the same as one at
    a time, and so are the actions of the MLP policies (:func:`greedy_predictor`: near-ties decided
    row by row); a CNN's may differ where batching changes its floating-point rounding (with a batch
    of 1, one episode at a time, nothing differs). CartPole without a video, more than one episode
    at a time, is stepped in arrays (:class:`~harness.envs.cartpole_batch.CartPoleBatch`: the env's own
    arithmetic, the same states; one episode steps faster through its env) where it observes its
    state, or the fast renderer's frames (:class:`~harness.envs.cartpole_batch.FramesBatch`: one
    renderer call a step, the same stacks). The video, if asked for, films the first seed's episode.

    :param arrays: False steps each episode's own env even where arrays would serve (bench_test's
        reference side).
    :param normalize: the observation statistics of a run trained under VecNormalize.
    """
    predict = greedy_predictor(model, normalize)
    pending = list(enumerate(seeds))[::-1]
    players = _players(config, video_dir) if arrays else _OneByOne(config, video_dir)
    scores: dict[int, Any] = {}
    while pending or len(players):
        while pending and len(players) < config.test_batch:
            players.add(*pending.pop())
        scores.update(players.step(predict(players.observations())))
    return [scores[index] for index in range(len(seeds))]


class _Players(Protocol):
    """The active episodes of :func:`run_episodes`, in the order their observations are stacked."""

    def __len__(self) -> int: ...

    def add(self, index: int, seed: int) -> None: ...

    def observations(self) -> np.ndarray: ...

    def step(self, actions: np.ndarray) -> list[tuple[int, Any]]: ...


def _players(config: Experiment, video_dir: Path | None) -> _Players:
    """CartPole's episodes in arrays where the env allows: state observations of one frame, or the
    fast renderer's frames (:class:`~harness.envs.cartpole_batch.FramesBatch`); else each in its own env."""
    if video_dir is not None or config.test_batch == 1 or (config.pixels and not fast_pixels(config)):
        return _OneByOne(config, video_dir)
    env = make_env(config)
    if isinstance(env, FastPixelObservation):
        limit = serves(env.env)
        if limit is not None:
            return FramesBatch(CartPoleBatch(env.env, limit), env.renderer, config.env.frame_stack)
    elif config.env.frame_stack == 1:
        limit = serves(env)
        if limit is not None:
            return CartPoleBatch(env, limit)
    env.close()
    return _OneByOne(config, video_dir)


class _OneByOne:
    """Each active episode in its own environment (:class:`_Episode`)."""

    def __init__(self, config: Experiment, video_dir: Path | None) -> None:
        self.config, self.video_dir = config, video_dir
        self.active: list[_Episode] = []

    def __len__(self) -> int:
        return len(self.active)

    def add(self, index: int, seed: int) -> None:
        self.active.append(_Episode(index, self.config, seed, self.video_dir if index == 0 else None))

    def observations(self) -> np.ndarray:
        return np.concatenate([episode.obs for episode in self.active])

    def step(self, actions: np.ndarray) -> list[tuple[int, Any]]:
        ended = [
            episode for episode, action in zip(self.active, actions, strict=True) if episode.step(action)
        ]
        self.active = [episode for episode in self.active if episode not in ended]
        return [(episode.index, episode.score) for episode in ended]


class _Episode:
    """One greedy episode, reset with its seed: in SB3's one-env DummyVecEnv (with its frame stack)
    where the experiment stacks frames, else on the environment itself, as that VecEnv steps it (the
    observation in the space's dtype with a batch axis, the same action, done = terminated or
    truncated) without its per-step copies. Its score is its length on CartPole, else its return."""

    def __init__(self, index: int, config: Experiment, seed: int, video_dir: Path | None) -> None:
        self.index, self.steps, self.reward = index, 0, 0.0
        self.by_length = config.env.id == PAPER_TASK  # CartPole's score is the episode length
        env = _episode_env(config, video_dir)
        self.dtype = env.observation_space.dtype
        self.env: gym.Env[Any, Any] | VecEnv
        if config.env.frame_stack > 1:
            self.env = frame_stack(DummyVecEnv([lambda: env]), config)
            self.env.seed(seed)
            obs = self.env.reset()
            assert isinstance(obs, np.ndarray)  # CartPole's spaces are Boxes, never dicts or tuples
        else:
            self.env = env
            obs = np.asarray(env.reset(seed=seed)[0], dtype=self.dtype)[None]
        self.obs = obs

    @property
    def score(self) -> int | float:
        return self.steps if self.by_length else self.reward

    def step(self, action: np.ndarray) -> bool:
        """Play ``action``; True (and the env closed) when the episode ended."""
        self.steps += 1
        if isinstance(self.env, VecEnv):
            obs, rewards, dones, _ = self.env.step(np.asarray(action)[None])
            reward, done = float(rewards[0]), bool(dones[0])
        else:
            raw, step_reward, terminated, truncated, _ = self.env.step(action)
            obs, done = np.asarray(raw, dtype=self.dtype)[None], terminated or truncated
            reward = float(step_reward)
        self.reward += reward
        if done:
            self.env.close()
            return True
        assert isinstance(obs, np.ndarray)
        self.obs = obs
        return False
