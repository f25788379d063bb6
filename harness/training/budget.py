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

from harness.config.experiment import Experiment
from harness.envs.episodes import EVAL_SEED_BASE, held_out_seeds, run_episodes
from harness.envs.normalize import ObservationStats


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
            StopOnEvalScore(
                config, stop.every, stop.episodes, stop.score, stop.consecutive, stop.keep_best, stop.confirm
            )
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

    def play(self, first: int, episodes: int) -> list[int] | list[float]:
        """Greedy scores of evaluation episodes ``first`` to ``first + episodes`` (their seeds are the
        same at every evaluation), timed as evaluation."""
        begin = time.perf_counter()
        seeds = held_out_seeds(first + episodes, EVAL_SEED_BASE)[first:]
        scores = run_episodes(self.model, self.config, seeds, normalize=ObservationStats.of(self.model))
        self.eval_seconds += time.perf_counter() - begin
        return scores

    def _evaluate(self) -> dict[str, float]:
        scores = self.play(0, self.episodes)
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
    :param confirm: with ``keep_best``, an evaluation whose mean reaches the best so far plays
        ``confirm`` more episodes (the next evaluation seeds), and competes with its mean over all
        ``episodes + confirm``. The best of many short evaluations is biased up by their noise; a
        confirmed best is not. The stop rule still reads the ``episodes``-episode means.
    """

    def __init__(
        self,
        config: Experiment,
        every: int,
        episodes: int,
        score: float,
        consecutive: int = 1,
        keep_best: bool = False,
        confirm: int = 0,
    ) -> None:
        self.streak, self.confirm = 0, confirm
        self.best: tuple[dict[str, float], dict[str, th.Tensor]] | None = None  # (result, parameters)
        self.restored: dict[str, float] | None = None  # the evaluation whose parameters were loaded back

        def keep_training(result: dict[str, float], model: BaseAlgorithm) -> bool:
            self.streak = self.streak + 1 if result["mean"] >= score else 0
            if keep_best and (self.best is None or result["mean"] >= self._score(self.best[0])):
                if confirm:
                    more = self.play(self.episodes, confirm)
                    result["confirmed"] = (result["mean"] * self.episodes + sum(more)) / (
                        self.episodes + confirm
                    )
                    self.logger.record("eval/confirmed_score", result["confirmed"])
                if self.best is None or self._score(result) >= self._score(self.best[0]):
                    state = {k: v.detach().clone() for k, v in model.policy.state_dict().items()}
                    self.best = (result, state)
            return self.streak < consecutive

        super().__init__(config, every, episodes, on_result=keep_training)

    @staticmethod
    def _score(result: dict[str, float]) -> float:
        """What an evaluation competes with for the kept place: its confirmed mean where it has one."""
        return result.get("confirmed", result["mean"])

    def _on_training_end(self) -> None:
        super()._on_training_end()
        if self.best is not None and not self.stopped and self.results[-1] is not self.best[0]:
            self.model.policy.load_state_dict(self.best[1])
            self.restored = self.best[0]

    def to_csv(self) -> str:
        """:meth:`PeriodicEval.to_csv` with a ``kept`` column: 1 on the evaluation whose parameters
        the final model holds (the restored best, or the last); with ``confirm``, a ``confirmed``
        column too: the mean over all the episodes of the evaluations that were confirmed."""
        if not self.results:
            return super().to_csv()
        kept = self.restored if self.restored is not None else self.results[-1]
        header, *rows = super().to_csv().splitlines()
        marked = [f"{row},{int(result is kept)}" for row, result in zip(rows, self.results, strict=True)]
        header += ",kept"
        if self.confirm:
            header += ",confirmed"
            confirmed = [f"{r['confirmed']:.2f}" if "confirmed" in r else "" for r in self.results]
            marked = [f"{row},{value}" for row, value in zip(marked, confirmed, strict=True)]
        return "\n".join([header, *marked]) + "\n"
