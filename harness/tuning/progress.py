"""The progress bar of a study: one bar over its work in env steps, so that its ETA is a real one
from the first seconds on, not after the first trial.

A trial's work is its seeds times its budget's env steps. A finished trial (complete or pruned)
counts all of it; a running one counts its finished seeds and, for the seed it trains, the timesteps
its run folder's episodes.csv has reached. tqdm's rate over that work gives the ETA; a pruned trial
counts whole, so the rate, and the ETA, average the study's pruning in as it goes.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import optuna
from optuna.trial import TrialState
from tqdm.auto import tqdm

from harness.runfolder.data import last_episode
from harness.tuning.outputs import FINISHED


class StudyProgress:
    """A bar over ``trials`` trials of ``seeds`` x ``steps`` env steps each.

    :param study: the study (any handle on its storage: the bar only reads it).
    :param trials_dir: where the trials' run folders are (``trial-N/seed-S``).
    """

    def __init__(
        self, study: optuna.Study, trials_dir: Path, trials: int, seeds: int, steps: int, enabled: bool = True
    ) -> None:
        self.study, self.trials_dir, self.trials, self.steps = study, trials_dir, trials, steps
        self.per_trial = seeds * steps
        self.bar = tqdm(
            total=trials * self.per_trial,
            initial=self.work_done(),
            unit="step",
            unit_scale=True,
            disable=not enabled,
        )

    def _running_steps(self, trial: optuna.trial.FrozenTrial) -> int:
        seeds, done = trial.user_attrs.get("seeds", []), len(trial.user_attrs.get("seed_values", []))
        current = 0
        if done < len(seeds) and (
            last := last_episode(self.trials_dir / f"trial-{trial.number}" / f"seed-{seeds[done]}")
        ):
            current = min(self.steps, int(last["timesteps"]))
        return done * self.steps + current

    def work_done(self, trials: list[optuna.trial.FrozenTrial] | None = None) -> int:
        """The env steps done so far, as the bar counts them (of ``trials``, the study's by default)."""
        trials = self.study.get_trials(deepcopy=False) if trials is None else trials
        finished = sum(t.state in FINISHED for t in trials)
        running = sum(self._running_steps(t) for t in trials if t.state == TrialState.RUNNING)
        return min(self.trials * self.per_trial, min(finished, self.trials) * self.per_trial + running)

    def tick(self) -> None:
        trials = self.study.get_trials(deepcopy=False)  # one read of the storage a tick
        self.bar.n = self.work_done(trials)
        finished = sum(t.state in FINISHED for t in trials)
        values = [t.value or 0.0 for t in trials if t.state == TrialState.COMPLETE]
        best = f", best {max(values):.1f}" if values else ""
        self.bar.set_postfix_str(f"{min(finished, self.trials)}/{self.trials} trials{best}")
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()

    @contextmanager
    def ticking(self, every: float = 1.0) -> Iterator[None]:
        """Tick every ``every`` seconds from a thread while the block runs (a worker in this process)."""
        stop = threading.Event()

        def run() -> None:
            while not stop.wait(every):
                self.tick()

        thread = threading.Thread(target=run, name="study-progress", daemon=True)
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()
            self.tick()
