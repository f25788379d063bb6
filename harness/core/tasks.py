"""The tasks an experiment may run on: any registered gymnasium environment with a Discrete action space
and a Box observation space, and what the harness knows of each.

CartPole-v1 is the paper's task and keeps its own parts (the reward shaping, the pixel pipeline, the fast
renderer, the arrays test path). Its score is the episode length, which is its unshaped return. On any
other task the score is the episode return of the environment as gymnasium registers it. "Solved" is the
spec's ``reward_threshold`` (CartPole-v1 475, Acrobot-v1 -100, LunarLander-v3 200); a task without one
has no solved line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harness.core.errors import HarnessError

PAPER_TASK = "CartPole-v1"
# ``--task`` names of the tasks that have rows, and their env ids (harness.reproduce --task).
TASKS = {"cartpole": "CartPole-v1", "acrobot": "Acrobot-v1", "lunarlander": "LunarLander-v3"}
# What a task needs beyond gymnasium's classic-control extra: the package to install for it.
NEEDS = {"Box2D": "box2d (pip install box2d, or make install, whose extras include it)"}


@dataclass(frozen=True)
class Task:
    """One environment as the report and the test protocol see it.

    :param id: the gymnasium id.
    :param threshold: the spec's ``reward_threshold``: a test mean at least this solves the task.
    :param max_steps: the spec's ``max_episode_steps`` (None: unlimited).
    """

    id: str
    threshold: float | None
    max_steps: int | None

    @property
    def paper(self) -> bool:
        """The paper's task, CartPole-v1 (its score is the episode length)."""
        return self.id == PAPER_TASK

    @property
    def short(self) -> str:
        return short_name(self.id)

    def solved(self, score: float) -> bool:
        return self.threshold is not None and score >= self.threshold


def short_name(env_id: str) -> str:
    """The ``--task`` name of an env id where it has one, else the id itself."""
    return next((short for short, known in TASKS.items() if known == env_id), env_id)


def task(env_id: str) -> Task:
    """The task of a registered env id (its spec only: nothing is built)."""
    spec = _spec(env_id, "env.id")
    return Task(env_id, spec.reward_threshold, spec.max_episode_steps)


def _spec(env_id: str, where: str) -> Any:
    import gymnasium as gym  # here: harness.runs reads run folders without importing gymnasium

    try:
        return gym.spec(env_id)
    except gym.error.Error:
        raise HarnessError(
            f"{where}: {env_id!r} is not a registered gymnasium environment (e.g. CartPole-v1, Acrobot-v1, "
            "LunarLander-v3)"
        ) from None


def check_task(env_id: str, source: str) -> Task:
    """The task of ``env_id`` once its environment is built and its spaces are the ones the harness
    supports (a Discrete action space, a Box observation space); else one line naming what is."""
    import gymnasium as gym
    from gymnasium import spaces

    if env_id == PAPER_TASK:
        return task(env_id)
    _spec(env_id, f"{source}: env.id")
    try:
        env = gym.make(env_id)
    except gym.error.DependencyNotInstalled as error:
        package = next((need for key, need in NEEDS.items() if key in str(error)), str(error).split(".")[0])
        raise HarnessError(f"{source}: env.id {env_id} needs {package}") from None
    try:
        action, observation = env.action_space, env.observation_space
    finally:
        env.close()
    if not isinstance(action, spaces.Discrete) or not isinstance(observation, spaces.Box):
        raise HarnessError(
            f"{source}: env.id {env_id} has a {type(action).__name__} action space and a "
            f"{type(observation).__name__} observation space; the harness supports a Discrete action space "
            "with a Box observation space (e.g. CartPole-v1, Acrobot-v1, LunarLander-v3)"
        )
    return task(env_id)
