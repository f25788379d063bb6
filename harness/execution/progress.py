"""The progress bar of ``make reproduce``: one bar over the matrix in estimated seconds of work.

A finished run counts its whole estimate; a running one the share of its budget done so far
(episodes or env steps, read from its episodes.csv each second), so a single long run moves the
bar too. tqdm's rate over that work, measured on this machine as the runs proceed, gives the ETA.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from harness.execution.pool import Event
from harness.runfolder.data import last_episode


@dataclass(frozen=True)
class Workload:
    """What a run's training counts to, the progress bar's unit of work: ``episodes`` or
    ``timesteps``, and how many."""

    unit: str
    size: int


def budget_done(run_dir: Path, budget: Workload) -> float:
    """The share of ``budget`` a run has trained so far, in [0, 1) (the test comes after)."""
    last = last_episode(run_dir)
    if last is None or budget.size <= 0:
        return 0.0
    value = int(last["episode"] if budget.unit == "episodes" else last["timesteps"])
    return min(0.99, value / budget.size)


class MatrixProgress:
    """Events from the worker pool and a tick each second move one bar.

    :param keys: the runs, in any order.
    :param run_dirs: each run's folder.
    :param budgets: each run's training budget.
    :param estimates: each run's expected seconds (the bar's units).
    """

    def __init__(
        self,
        keys: Sequence[str],
        run_dirs: Mapping[str, Path],
        budgets: Mapping[str, Workload],
        estimates: Mapping[str, float],
        enabled: bool = True,
    ) -> None:
        self.keys, self.run_dirs, self.budgets, self.estimates = list(keys), run_dirs, budgets, estimates
        self.running: set[str] = set()
        self.finished = 0
        self.finished_s = 0.0
        self.failures: list[str] = []
        self.total = round(sum(estimates[key] for key in self.keys))
        self.bar = tqdm(
            total=self.total,
            unit="s",
            dynamic_ncols=True,
            disable=not enabled,
            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} s of work{postfix} [{elapsed}<{remaining}]",
        )
        self._show()

    def work_done(self) -> float:
        """Estimated seconds of work done: finished runs whole, running ones by their budget's share."""
        running = sum(
            self.estimates[k] * budget_done(self.run_dirs[k], self.budgets[k]) for k in self.running
        )
        return self.finished_s + running

    def _show(self) -> None:
        self.bar.n = min(self.total, round(self.work_done()))
        names = ", ".join(sorted(self.running))
        self.bar.set_postfix_str(f"{self.finished}/{len(self.keys)} runs; {names}"[:80], refresh=False)
        self.bar.refresh()

    def on_event(self, event: Event) -> None:
        if event.kind == "start":
            self.running.add(event.key)
        else:
            self.running.discard(event.key)
            self.finished += 1
            self.finished_s += self.estimates[event.key]
            if event.kind != "done":
                self.failures.append(f"{event.key}: {event.detail or event.kind}")
        self._show()

    def tick(self) -> None:
        self._show()

    def close(self) -> None:
        self.bar.close()
