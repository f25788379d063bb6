"""Budgets and stop rules as SB3 callbacks: episode budgets, the paper's stop-at-500, periodic
greedy evaluations and the evaluation stop."""

from __future__ import annotations

import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, StopTrainingOnMaxEpisodes
from tqdm.auto import tqdm

from harness.config import Experiment
from harness.episodes import EVAL_SEED_BASE, held_out_seeds, run_episodes


def budget_callbacks(config: Experiment) -> tuple[int, list[BaseCallback]]:
    """Total timesteps for SB3's learn() and the callbacks that end training earlier."""
    budget = config.budget
    callbacks: list[BaseCallback] = []
    if budget.episodes:
        max_steps = gym.spec(config.env.id).max_episode_steps or 10_000
        total = budget.episodes * max_steps * config.env.n_envs  # an upper bound; episodes stop it
        callbacks.append(StopTrainingOnMaxEpisodes(budget.episodes))
    else:
        assert budget.timesteps is not None, "the schema asks for episodes or timesteps"
        total = budget.timesteps
    if budget.stop_score:
        callbacks.append(StopOnScore(budget.stop_score))
    if stop := budget.eval_stop:
        callbacks.append(
            StopOnEvalScore(config, stop.every, stop.episodes, stop.score, stop.consecutive, stop.keep_best)
        )
    return total, callbacks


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


class EpisodeProgressBar(BaseCallback):
    """A progress bar like SB3's (``progress_bar=True``), counted in episodes, for episode budgets."""

    def __init__(self, episodes: int) -> None:
        super().__init__()
        self.episodes = episodes

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.episodes, unit="episode", dynamic_ncols=True)

    def _on_step(self) -> bool:
        finished = int(np.sum(self.locals["dones"]))
        if finished:
            self.bar.update(finished)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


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
        config: Experiment,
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
        self.logger.record("eval/mean_score", result["mean"])  # TensorBoard, at SB3's next dump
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

    def to_csv(self) -> str:
        """The results as ``evaluations.csv``: timesteps, wall_s (evaluations left out), mean."""
        rows = [f"{r['timesteps']:.0f},{r['wall_s']:.3f},{r['mean']:.2f}" for r in self.results]
        return "\n".join(["timesteps,wall_s,mean", *rows]) + "\n"

    def first_reaching(self, score: float) -> dict[str, float] | None:
        """The first evaluation whose mean reached ``score``, if any."""
        return next((r for r in self.results if r["mean"] >= score), None)


class StopOnEvalScore(PeriodicEval):
    """Stop once ``consecutive`` periodic greedy evaluations in a row (on evaluation seeds) reach
    ``score``: a validated stop, which a lucky evaluation alone cannot pass when ``consecutive`` > 1.

    :param keep_best: when the budget ends before the stop fires, load the policy parameters of the
        best evaluation (the latest of equal means) back, so that the run's model, its test and its
        saved model.zip are the best-evaluated policy rather than wherever training drifted last.
    """

    def __init__(
        self,
        config: Experiment,
        every: int,
        episodes: int,
        score: float,
        consecutive: int = 1,
        keep_best: bool = False,
    ) -> None:
        self.streak = 0
        self.best: tuple[dict[str, float], dict[str, th.Tensor]] | None = None  # (result, parameters)
        self.restored: dict[str, float] | None = None  # the evaluation whose parameters were loaded back

        def keep_training(result: dict[str, float], model: BaseAlgorithm) -> bool:
            self.streak = self.streak + 1 if result["mean"] >= score else 0
            if keep_best and (self.best is None or result["mean"] >= self.best[0]["mean"]):
                state = {k: v.detach().clone() for k, v in model.policy.state_dict().items()}
                self.best = (result, state)
            return self.streak < consecutive

        super().__init__(config, every, episodes, on_result=keep_training)

    def _on_training_end(self) -> None:
        super()._on_training_end()
        if self.best is not None and not self.stopped and self.results[-1] is not self.best[0]:
            self.model.policy.load_state_dict(self.best[1])
            self.restored = self.best[0]

    def to_csv(self) -> str:
        """:meth:`PeriodicEval.to_csv` with a ``kept`` column: 1 on the evaluation whose parameters
        the final model holds (the restored best, or the last)."""
        if not self.results:
            return super().to_csv()
        kept = self.restored if self.restored is not None else self.results[-1]
        header, *rows = super().to_csv().splitlines()
        marked = [f"{row},{int(result is kept)}" for row, result in zip(rows, self.results, strict=True)]
        return "\n".join([f"{header},kept", *marked]) + "\n"
