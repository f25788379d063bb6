"""Per-update metrics that an algorithm accumulates and the harness drains once per episode."""

from __future__ import annotations


class RunningMeans:
    """Sums and counts of named values since the last :meth:`drain`.

    The algorithm adds one value per gradient step (loss, accuracy); the harness's episode
    logger drains the means once per episode.
    """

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
