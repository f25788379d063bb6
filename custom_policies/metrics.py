"""The contract between an algorithm and the harness's episode logger: per-gradient-step metrics.

An algorithm that computes metrics at each gradient step (the paper's loss and accuracy) inherits
:class:`ReportsStepMetrics`, adds values with ``self.step_metrics.add(...)`` and lists their names in
``step_metric_names``. The logger calls :meth:`ReportsStepMetrics.drain_step_metrics` once per
finished episode and writes each name as a column, so both sides agree on names, not positions.
"""

from __future__ import annotations

from typing import ClassVar


class RunningMeans:
    """Sums and counts of named values since the last :meth:`drain`."""

    def __init__(self) -> None:
        self._sums: dict[str, float] = {}
        self._counts: dict[str, int] = {}

    def add(self, **values: float) -> None:
        for name, value in values.items():
            self._sums[name] = self._sums.get(name, 0.0) + float(value)
            self._counts[name] = self._counts.get(name, 0) + 1

    def drain(self) -> dict[str, float]:
        """Return the mean of each name added since the last drain, then start afresh."""
        means = {name: self._sums[name] / self._counts[name] for name in self._sums}
        self._sums.clear()
        self._counts.clear()
        return means


class ReportsStepMetrics:
    """Mixin for an SB3 algorithm whose ``train()`` records per-gradient-step metrics.

    :cvar step_metric_names: the names ``train()`` adds; :meth:`drain_step_metrics` returns a subset
        (none before the first gradient step).
    """

    step_metric_names: ClassVar[tuple[str, ...]] = ()
    step_metrics: RunningMeans

    def drain_step_metrics(self) -> dict[str, float]:
        """Means of each metric over the gradient steps since the last call."""
        return self.step_metrics.drain()
