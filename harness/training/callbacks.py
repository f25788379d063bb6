"""Logging callbacks: the paper's per-episode and per-epoch metrics, to CSV and TensorBoard.

The contract with the algorithms: per-step metrics come through
:class:`~custom_policies.metrics.ReportsStepMetrics`, the value estimate and epsilon through the
method's entry (:class:`~harness.config.methods.Method`), and the observations each action was chosen on
through :class:`VecEpisodeStates`, a VecEnvWrapper. CSV and TensorBoard columns are named, never
positional.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path
from typing import IO, Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import TensorBoardOutputFormat
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn
from torch.utils.tensorboard import SummaryWriter

from custom_policies.metrics import ReportsStepMetrics
from harness.config.methods import Method

EPISODE_COLUMNS = (
    "episode",
    "timesteps",
    "score",
    "reward",
    "loss",
    "accuracy",
    "q_value",
    "epsilon",
    "wall_s",
)
EPOCH_COLUMNS = (
    "epoch",
    "timesteps",
    "policy_loss",
    "value_loss",
    "value",
    "approx_kl",
    "actor_iterations",
    "critic_iterations",
    "wall_s",
)
VALUE_BATCH = 64
PAPER_METRICS = ("score", "reward", "loss", "accuracy", "q_value")  # the paper's figures 2-11
# TensorBoard's custom-scalars layout: the paper's five metrics per episode, and per env step beside
# SB3's own rollout/ curves.
LAYOUT = {
    "paper, per episode": {m: ["Multiline", [f"paper/{m}"]] for m in PAPER_METRICS},
    "paper, per env step": {
        m: ["Multiline", [f"paper_steps/{m}", *(["rollout/ep_len_mean"] if m == "score" else [])]]
        for m in PAPER_METRICS
    },
}


class VecEpisodeStates(VecEnvWrapper):
    """Keeps, per env, the observations of the running episode: the ones its actions were chosen on.

    :meth:`pop_episode` hands over a finished episode's observations (and forgets them).
    """

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self._current: VecEnvObs | None = None
        self._episodes: list[list[np.ndarray[Any, Any]]] = [[] for _ in range(venv.num_envs)]
        self._finished: dict[int, np.ndarray[Any, Any]] = {}

    def reset(self) -> VecEnvObs:
        self._current = self.venv.reset()
        self._episodes = [[] for _ in range(self.num_envs)]
        return self._current

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        acted_on = self._current
        assert isinstance(acted_on, np.ndarray), "reset() comes first; CartPole observations are arrays"
        for index in range(self.num_envs):
            self._episodes[index].append(np.array(acted_on[index]))
            if dones[index]:
                self._finished[index] = np.stack(self._episodes[index])
                self._episodes[index] = []
        self._current = obs
        return obs, rewards, dones, infos

    def pop_episode(self, index: int) -> np.ndarray[Any, Any]:
        """The observations of env ``index``'s episode that ended at the last step."""
        return self._finished.pop(index)


def state_values(
    model: BaseAlgorithm, method: Method, observations: np.ndarray[Any, Any]
) -> np.ndarray[Any, Any]:
    """The method's value estimate (max Q, or V) for a batch of observations, in batches of VALUE_BATCH."""
    policy = model.policy
    values = []
    with th.inference_mode():
        for start in range(0, len(observations), VALUE_BATCH):
            obs, _ = policy.obs_to_tensor(observations[start : start + VALUE_BATCH])
            assert isinstance(obs, th.Tensor)
            values.append(method.value_estimate(policy, obs).float().cpu().numpy())
    return np.concatenate(values)


class _CsvScalars(BaseCallback):
    """Rows to a CSV file in the run folder and, as ``paper/<column>``, to SB3's TensorBoard writer.

    :cvar columns: the CSV's columns; ``index`` is TensorBoard's step, ``scalars`` its values.
    """

    columns: ClassVar[tuple[str, ...]] = ()
    index: ClassVar[str] = ""
    scalars: ClassVar[tuple[str, ...]] = ()
    filename: ClassVar[str] = ""

    def __init__(self, run_dir: Path) -> None:
        super().__init__()
        self.run_dir = Path(run_dir)

    def _on_training_start(self) -> None:
        self._start = time.perf_counter()
        self._file: IO[str] = open(self.run_dir / self.filename, "w", newline="")  # noqa: SIM115 - closed at the end
        self._csv = csv.DictWriter(self._file, fieldnames=self.columns)
        self._csv.writeheader()
        self._tensorboard: SummaryWriter | None = next(
            (f.writer for f in self.model.logger.output_formats if isinstance(f, TensorBoardOutputFormat)),
            None,
        )

    def _write(self, row: dict[str, Any]) -> None:
        row["wall_s"] = round(time.perf_counter() - self._start, 3)
        self._csv.writerow({c: "" if row.get(c) is None else row[c] for c in self.columns})
        self._file.flush()
        if self._tensorboard is not None:
            for column in self.scalars:
                value = row.get(column)
                if value is not None and math.isfinite(value):
                    self._tensorboard.add_scalar(f"paper/{column}", value, row[self.index])
                    self._tensorboard.add_scalar(f"paper_steps/{column}", value, row["timesteps"])

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._file.close()
        if self._tensorboard is not None:
            self._tensorboard.flush()


class EpisodeLogger(_CsvScalars):
    """One ``episodes.csv`` row per finished training episode: score, reward and the paper's metrics.

    score is the episode length on CartPole (``by_length``) and the episode return elsewhere, reward
    the sum of shaped rewards (from SB3's Monitor, under any VecNormalize: the env's own rewards). loss and
    accuracy are means over the gradient steps since the previous episode, from an algorithm that
    :class:`~custom_policies.metrics.ReportsStepMetrics`. q_value is the mean over the episode's
    states of the method's value estimate, computed with the network at the episode's end in one
    batched pass. epsilon is the exploration rate of an epsilon-greedy method.

    :param run_dir: the run folder.
    :param method: the method's entry: its value estimate and whether it explores.
    :param states: the training env's :class:`VecEpisodeStates` wrapper.
    :param by_length: score an episode by its length (CartPole), else by its return.
    """

    columns = EPISODE_COLUMNS
    index = "episode"
    scalars = ("score", "reward", "loss", "accuracy", "q_value", "epsilon")
    filename = "episodes.csv"

    def __init__(
        self, run_dir: Path, method: Method, states: VecEpisodeStates, by_length: bool = True
    ) -> None:
        super().__init__(run_dir)
        self.method, self.states, self.by_length = method, states, by_length

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._episodes = 0
        if self._tensorboard is not None:
            self._tensorboard.add_custom_scalars(LAYOUT)

    def _on_step(self) -> bool:
        for index, done in enumerate(self.locals["dones"]):
            if done:
                self._log_episode(self.locals["infos"][index], self.states.pop_episode(index))
        return True

    def _log_episode(self, info: dict[str, Any], states: np.ndarray[Any, Any]) -> None:
        self._episodes += 1
        model = self.model
        metrics = model.drain_step_metrics() if isinstance(model, ReportsStepMetrics) else {}
        epsilon = getattr(model, "exploration_rate", None) if self.method.explores else None
        self._write(
            {
                "episode": self._episodes,
                "timesteps": self.num_timesteps,
                "score": int(info["episode"]["l"]) if self.by_length else float(info["episode"]["r"]),
                "reward": float(info["episode"]["r"]),
                **metrics,
                "q_value": float(state_values(model, self.method, states).mean()),
                "epsilon": None if epsilon is None else float(epsilon),
            }
        )


class EpochLogger(_CsvScalars):
    """One ``epochs.csv`` row per on-policy update: losses, mean value, approx KL, iterations run.

    The losses come from what the algorithm logged with SB3's logger during ``train()``, so SB3's
    PPO and TRPO fill the same columns as the paper's PPO where they have them; value is the mean
    critic value over the epoch's rollout.
    """

    columns = EPOCH_COLUMNS
    index = "epoch"
    scalars = ("policy_loss", "value_loss", "value", "approx_kl", "actor_iterations", "critic_iterations")
    filename = "epochs.csv"
    sb3_keys: ClassVar[dict[str, tuple[str, ...]]] = {
        "policy_loss": ("train/policy_gradient_loss",),
        "value_loss": ("train/value_loss",),
        "approx_kl": ("train/approx_kl", "train/kl_divergence_loss"),
        "actor_iterations": ("train/actor_iterations",),
        "critic_iterations": ("train/critic_iterations",),
    }

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._epochs = 0
        self._value: float | None = None

    def _on_rollout_end(self) -> None:
        assert isinstance(self.model, OnPolicyAlgorithm), "EpochLogger is for on-policy methods"
        self._value = float(self.model.rollout_buffer.values.mean())

    def _log_epoch(self) -> None:
        logged = self.model.logger.name_to_value
        if self._value is None or not any(key in logged for keys in self.sb3_keys.values() for key in keys):
            return  # no update since the last row
        self._epochs += 1
        row: dict[str, Any] = {"epoch": self._epochs, "timesteps": self.num_timesteps, "value": self._value}
        for column, keys in self.sb3_keys.items():
            row[column] = next((logged[key] for key in keys if key in logged), None)
        self._write(row)
        self._value = None

    def _on_rollout_start(self) -> None:
        self._log_epoch()  # the update that followed the previous rollout

    def _on_training_end(self) -> None:
        self._log_epoch()
        super()._on_training_end()
