"""Greedy episodes on held-out reset seeds: the test protocol, and periodic evaluation during training."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RecordVideo
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from harness.config import Experiment
from harness.envs import frame_stack, make_env

TEST_SEED_BASE = 1_000_000  # final test episodes (harness.evaluate)
EVAL_SEED_BASE = 2_000_000  # periodic evaluations during training and tuning, disjoint from the test's
MAX_TRAIN_SEED = TEST_SEED_BASE - 1
# Training seeds (torch, env) of tuning: trials and the validation stage, disjoint from each other and
# from the seeds `make reproduce` trains (0 .. --seeds - 1).
TRIAL_SEED_BASE = 100_000
VALIDATION_SEED_BASE = 200_000


def held_out_seeds(episodes: int, base: int = TEST_SEED_BASE) -> list[int]:
    """One reset seed per episode, the same for every run, disjoint from the training seeds."""
    return [base + i for i in range(episodes)]


def _episode_env(config: Experiment, video_dir: Path | None) -> VecEnv:
    def make() -> gym.Env[Any, Any]:
        if video_dir is None:
            return make_env(config)
        env = make_env(config, render_mode="rgb_array")
        # Only the first episode is filmed (SB3's auto-reset counts as an episode start too).
        return RecordVideo(
            env, str(video_dir), episode_trigger=lambda episode: episode == 0, name_prefix="test"
        )

    return frame_stack(DummyVecEnv([make]), config)


def run_episodes(
    model: BaseAlgorithm, config: Experiment, seeds: list[int], video_dir: Path | None = None
) -> list[int]:
    """Scores (episode lengths) of greedy episodes (argmax Q / most probable action), one per seed."""
    env = _episode_env(config, video_dir)
    scores = []
    for seed in seeds:
        env.seed(seed)
        obs = env.reset()
        steps, done = 0, False
        while not done:
            assert isinstance(obs, np.ndarray)  # CartPole's spaces are Boxes, never dicts or tuples
            action, _ = model.predict(obs, deterministic=True)
            obs, _, dones, _ = env.step(action)
            steps, done = steps + 1, bool(dones[0])
        scores.append(steps)
    env.close()
    return scores
