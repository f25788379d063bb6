"""``python -m harness.evaluate RUN_DIR``: greedy test episodes on held-out seeds -> test.json (+ video)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.wrappers import RecordVideo
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

from harness.config import load_config_file
from harness.envs import make_env
from harness.errors import ArgumentParser, HarnessError, run_cli
from harness.registry import load_model
from harness.rundir import read_status, write_atomic

TEST_SEED_BASE = 1_000_000  # training seeds are below this (harness.train.MAX_SEED)


def held_out_seeds(episodes: int) -> list[int]:
    """One reset seed per test episode, the same for every run, disjoint from training seeds."""
    return [TEST_SEED_BASE + i for i in range(episodes)]


def _test_env(config: dict[str, Any], video_dir: Path | None) -> DummyVecEnv | VecFrameStack:
    def make() -> Any:
        if video_dir is None:
            return make_env(config)
        env = make_env(config, render_mode="rgb_array")
        # Only the first test episode is filmed (SB3's auto-reset counts as an episode start too).
        return RecordVideo(
            env, str(video_dir), episode_trigger=lambda episode: episode == 0, name_prefix="test"
        )

    vec_env = DummyVecEnv([make])
    frame_stack = config["env"]["frame_stack"]
    return VecFrameStack(vec_env, frame_stack) if frame_stack > 1 else vec_env


def run_episodes(
    model: Any, config: dict[str, Any], seeds: list[int], video_dir: Path | None = None
) -> list[int]:
    """Scores (episode lengths) of greedy episodes, one per reset seed."""
    env = _test_env(config, video_dir)
    scores = []
    for seed in seeds:
        env.seed(seed)
        obs = env.reset()
        steps, done = 0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, dones, _ = env.step(action)
            steps, done = steps + 1, bool(dones[0])
        scores.append(steps)
    env.close()
    return scores


def evaluate(run_dir: Path, episodes: int | None = None, video: bool = False, device: str = "cpu") -> dict:
    """Play the test episodes of a finished run and write ``test.json``."""
    run_dir = Path(run_dir)
    if not (run_dir / "config.yaml").is_file():
        raise HarnessError(
            f"{run_dir} is not a run folder (no config.yaml); train one with python -m harness.train"
        )
    if read_status(run_dir) != "done" or not (run_dir / "model.zip").is_file():
        raise HarnessError(f"{run_dir} holds no finished run (status {read_status(run_dir)}); train it first")
    config = load_config_file(run_dir / "config.yaml")
    episodes = episodes or config["test"]["episodes"]
    if episodes <= 0:
        raise HarnessError(f"--episodes must be positive, got {episodes}")
    model = load_model(config, str(run_dir / "model.zip"), device=device)
    seeds = held_out_seeds(episodes)
    scores = run_episodes(model, config, seeds, run_dir / "videos" if video else None)
    result = {
        "mean": float(np.mean(scores)),
        "std": float(np.std(scores)),
        "min": int(np.min(scores)),
        "max": int(np.max(scores)),
        "scores": scores,
        "episodes": episodes,
        "seeds": seeds,
        "paper_score": config.get("paper_score"),
    }
    write_atomic(run_dir / "test.json", json.dumps(result, indent=1) + "\n")
    return result


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.evaluate", description=__doc__)
    parser.add_argument("run_dir", type=Path, help="a run folder written by python -m harness.train")
    parser.add_argument(
        "--episodes", type=int, help="test episodes (default: the experiment's test.episodes)"
    )
    parser.add_argument("--video", action="store_true", help="also write videos/test-episode-0.mp4")
    parser.add_argument("--device", default="cpu", help="torch device (default cpu)")
    args = parser.parse_args(argv)
    result = evaluate(args.run_dir, args.episodes, args.video, args.device)
    print(
        f"{args.run_dir}: {result['mean']:.2f} ± {result['std']:.2f} over {result['episodes']} episodes "
        f"(min {result['min']}, max {result['max']}; paper {result['paper_score']})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.evaluate", main))
