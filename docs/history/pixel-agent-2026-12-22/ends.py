"""How a pixel run's greedy test episodes end: the cart's position and the pole's angle at the end.

``python docs/pixel-agent-2026-12-22/ends.py RUN_DIR [EPISODES]`` plays the run's first EPISODES
test episodes (seeds 1,000,000 and up, as harness.evaluate) one at a time on the run's own frames
and prints, per episode, its length and the state the env ended in: ``x`` when the cart left
[-2.4, 2.4], ``angle`` when the pole passed 12 degrees, ``time`` at the 500-step limit.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

from harness.config import read_run_config
from harness.envs import frame_stack, make_env
from harness.episodes import held_out_seeds
from harness.safe_load import load_model

run = Path(sys.argv[1])
episodes = int(sys.argv[2]) if len(sys.argv) > 2 else 20
config, _ = read_run_config(run / "config.yaml")
model = load_model(config, run / "model.zip")
venv = frame_stack(DummyVecEnv([lambda: make_env(config)]), config)
cartpole = venv.venv.envs[0].unwrapped if hasattr(venv, "venv") else venv.envs[0].unwrapped
last: list[np.ndarray] = []
step = cartpole.step


def recording_step(action):  # the state after each step, before the vec env's auto-reset
    result = step(action)
    last[:] = [np.array(cartpole.state)]
    return result


cartpole.step = recording_step
ends = Counter()
for seed in held_out_seeds(episodes):
    venv.seed(seed)
    obs, length, done = venv.reset(), 0, [False]
    while not done[0]:
        obs, _, done, _ = venv.step(model.predict(obs, deterministic=True)[0])
        length += 1
    x, _, angle, _ = last[0]
    end = "time" if length == 500 else ("x" if abs(x) > 2.4 else "angle")
    ends[end] += 1
    print(f"seed {seed}: {length} steps, ends by {end}: x {x:+.2f}, angle {angle:+.3f}")
print(dict(ends))
