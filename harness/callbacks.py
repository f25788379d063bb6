"""Callbacks: the paper's per-episode and per-epoch metrics, episode budgets and the stop rule."""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback
from stable_baselines3.common.logger import TensorBoardOutputFormat
from tqdm.auto import tqdm

from harness.episodes import EVAL_SEED_BASE, held_out_seeds, run_episodes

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


def _values(policy: Any, obs: th.Tensor) -> th.Tensor:
    if hasattr(policy, "predict_values"):
        return policy.predict_values(obs).flatten()
    if hasattr(policy, "q_net"):
        return policy.q_net(obs).max(dim=1).values
    return policy.quantile_net(obs).mean(dim=1).max(dim=1).values


def state_values(model: BaseAlgorithm, observations: np.ndarray) -> np.ndarray | None:
    """max_a Q(s, a) (value-based methods) or V(s) (actor-critics) for a batch of observations.

    Runs in batches of VALUE_BATCH: bounded memory for pixel episodes.
    """
    policy = model.policy
    if not any(hasattr(policy, name) for name in ("predict_values", "q_net", "quantile_net")):
        return None
    values = []
    with th.inference_mode():
        for start in range(0, len(observations), VALUE_BATCH):
            obs, _ = policy.obs_to_tensor(observations[start : start + VALUE_BATCH])
            values.append(_values(policy, obs).float().cpu().numpy())
    return np.concatenate(values)


class _CsvScalars(BaseCallback):
    """Rows to a CSV file in the run folder and, as ``paper/<column>``, to SB3's TensorBoard writer."""

    columns: tuple[str, ...] = ()
    filename = ""

    def __init__(self, run_dir: Path) -> None:
        super().__init__()
        self.run_dir = Path(run_dir)

    def _on_training_start(self) -> None:
        self._start = time.perf_counter()
        self._file = open(self.run_dir / self.filename, "w", newline="")  # noqa: SIM115 - closed at the end
        self._csv = csv.writer(self._file)
        self._csv.writerow(self.columns)
        self._tensorboard = next(
            (f.writer for f in self.model.logger.output_formats if isinstance(f, TensorBoardOutputFormat)),
            None,
        )

    def _write(self, row: dict[str, Any]) -> None:
        row["wall_s"] = round(time.perf_counter() - self._start, 3)
        self._csv.writerow(["" if row.get(c) is None else row[c] for c in self.columns])
        self._file.flush()
        if self._tensorboard is not None:
            step = row[self.columns[0]]
            for column in self.columns[2:-1]:
                value = row.get(column)
                if value is not None and math.isfinite(value):
                    self._tensorboard.add_scalar(f"paper/{column}", value, step)

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._file.close()
        if self._tensorboard is not None:
            self._tensorboard.flush()


class EpisodeLogger(_CsvScalars):
    """One ``episodes.csv`` row per finished training episode: score, reward and the paper's metrics.

    score is the episode length and reward the sum of shaped rewards (from SB3's Monitor). loss and
    accuracy are means over the gradient steps since the previous episode, when the algorithm
    reports them (a ``paper_metrics`` RunningMeans, as PaperDQN has). q_value is the mean over the
    episode's states of max_a Q(s, a) (or V(s)), computed with the network at the episode's end in
    one batched forward pass.
    """

    columns = EPISODE_COLUMNS
    filename = "episodes.csv"

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._episodes = 0
        self._states: list[list[np.ndarray]] = [[] for _ in range(self.training_env.num_envs)]

    def _on_step(self) -> bool:
        last_obs = self.model._last_obs  # the observations the actions were chosen on
        for index, done in enumerate(self.locals["dones"]):
            self._states[index].append(last_obs[index])  # type: ignore[index]
            if done:
                self._log_episode(self.locals["infos"][index], np.stack(self._states[index]))
                self._states[index] = []
        return True

    def _log_episode(self, info: dict[str, Any], states: np.ndarray) -> None:
        self._episodes += 1
        metrics = getattr(self.model, "paper_metrics", None)
        drained = metrics.drain() if metrics is not None else {}
        values = state_values(self.model, states)
        epsilon = getattr(self.model, "exploration_rate", None)
        self._write(
            {
                "episode": self._episodes,
                "timesteps": self.num_timesteps,
                "score": int(info["episode"]["l"]),
                "reward": float(info["episode"]["r"]),
                "loss": drained.get("loss"),
                "accuracy": drained.get("accuracy"),
                "q_value": None if values is None else float(values.mean()),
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
        self._value = float(self.model.rollout_buffer.values.mean())  # type: ignore[attr-defined]

    def _log_epoch(self) -> None:
        logged = self.model.logger.name_to_value
        if self._value is None or not any(key in logged for keys in self.sb3_keys.values() for key in keys):
            return  # no update since the last row
        self._epochs += 1
        row = {"epoch": self._epochs, "timesteps": self.num_timesteps, "value": self._value}
        for column, keys in self.sb3_keys.items():
            row[column] = next((logged[key] for key in keys if key in logged), None)
        self._write(row)
        self._value = None

    def _on_rollout_start(self) -> None:
        self._log_epoch()  # the update that followed the previous rollout

    def _on_training_end(self) -> None:
        self._log_epoch()
        super()._on_training_end()


class StopOnScore(BaseCallback):
    """Stop training at the first episode whose score (length) reaches ``score``: the paper's rule."""

    def __init__(self, score: float) -> None:
        super().__init__()
        self.score = score

    def _on_step(self) -> bool:
        return not any(
            done and info["episode"]["l"] >= self.score
            for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True)
        )


class EpisodeProgressBar(ProgressBarCallback):
    """SB3's progress bar counted in episodes, for experiments whose budget is episodes."""

    def __init__(self, episodes: int) -> None:
        super().__init__()
        self.episodes = episodes

    def _on_training_start(self) -> None:
        self.pbar = tqdm(total=self.episodes, unit="episode", dynamic_ncols=True)

    def _on_step(self) -> bool:
        finished = int(np.sum(self.locals["dones"]))
        if finished:
            self.pbar.update(finished)
        return True


class PeriodicEval(BaseCallback):
    """Every ``every`` env steps, greedy episodes on evaluation seeds (disjoint from training and test).

    Each result is ``{"timesteps", "wall_s", "mean"}``, where wall_s is training time with the
    evaluations themselves left out. ``on_result(result, model)`` may return False to stop training
    (pruning). With ``final``, the model is evaluated once more when training ends between two
    scheduled evaluations. Greedy prediction draws no random numbers, so evaluating does not change
    the training run.
    """

    def __init__(
        self,
        config: dict[str, Any],
        every: int,
        episodes: int = 5,
        on_result: Callable[[dict[str, float], BaseAlgorithm], bool] | None = None,
        final: bool = False,
    ) -> None:
        super().__init__()
        self.config, self.every, self.episodes, self.on_result = config, every, episodes, on_result
        self.final = final
        self.results: list[dict[str, float]] = []
        self.stopped = False
        self.eval_seconds = 0.0  # time spent in evaluations, left out of each result's wall_s

    def _on_training_start(self) -> None:
        self._start = time.perf_counter()
        self.eval_seconds = 0.0
        self._next = self.every

    def _evaluate(self) -> dict[str, float]:
        begin = time.perf_counter()
        scores = run_episodes(self.model, self.config, held_out_seeds(self.episodes, EVAL_SEED_BASE))
        self.eval_seconds += time.perf_counter() - begin
        result = {
            "timesteps": self.num_timesteps,
            "wall_s": time.perf_counter() - self._start - self.eval_seconds,
            "mean": float(np.mean(scores)),
        }
        self.results.append(result)
        return result

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next += self.every
        result = self._evaluate()
        self.stopped = self.on_result is not None and not self.on_result(result, self.model)
        return not self.stopped

    def _on_training_end(self) -> None:
        last = self.results[-1]["timesteps"] if self.results else 0
        if self.final and not self.stopped and self.num_timesteps > last:
            self._evaluate()

    def first_reaching(self, score: float) -> dict[str, float] | None:
        """The first evaluation whose mean reached ``score``, if any."""
        return next((r for r in self.results if r["mean"] >= score), None)


class StopOnEvalScore(PeriodicEval):
    """Stop once a periodic greedy evaluation (on evaluation seeds) reaches ``score``: a validated stop."""

    def __init__(self, config: dict[str, Any], every: int, episodes: int, score: float) -> None:
        super().__init__(config, every, episodes, on_result=lambda result, _model: result["mean"] < score)
