"""Figures for the report: learning curves with a CI band across seeds, and a performance profile."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from harness.rundata import RunData

LABELS = {
    "loss": "TD loss (MSE)",
    "score": "score (steps)",
    "q_value": "mean max-Q / value",
    "reward": "shaped reward",
    "accuracy": "accuracy",
}


def _band(curves: pd.DataFrame) -> tuple[pd.Series, pd.Series, pd.Series]:
    """Mean and 95% normal CI across seeds (columns), per episode (rows); seeds stop at different episodes."""
    mean = curves.mean(axis=1)
    count = curves.notna().sum(axis=1)
    half = 1.96 * curves.std(axis=1, ddof=1).fillna(0) / np.sqrt(count)
    return mean, mean - half, mean + half


def learning_curves(found: dict[str, list[RunData]], metric: str, path: Path) -> None:
    """One panel per experiment: ``metric`` per training episode, mean line and CI band over seeds."""
    names = list(found)
    columns = min(4, len(names))
    rows = math.ceil(len(names) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4 * columns, 3 * rows), squeeze=False)
    for axis, name in zip(axes.flat, names, strict=False):
        curves = pd.concat(
            {run.seed: run.episodes.set_index("episode")[metric] for run in found[name]}, axis=1
        )
        if curves.notna().sum().sum() == 0:
            axis.text(0.5, 0.5, f"{metric}: not used", ha="center", va="center", transform=axis.transAxes)
        else:
            mean, low, high = _band(curves.astype(float))
            axis.plot(mean.index, mean.values, linewidth=1.2)
            axis.fill_between(mean.index, low.values, high.values, alpha=0.25)
        axis.set_title(f"{name} ({len(found[name])} seeds)", fontsize=9)
        axis.set_xlabel("episode", fontsize=8)
        axis.set_ylabel(LABELS.get(metric, metric), fontsize=8)
        axis.tick_params(labelsize=7)
    for axis in list(axes.flat)[len(names) :]:
        axis.set_visible(False)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def performance_profile(found: dict[str, list[RunData]], path: Path) -> None:
    """Fraction of test episodes (all seeds pooled) scoring above tau, for tau in 0..500, per experiment."""
    taus = np.linspace(0, 500, 101)
    figure, axis = plt.subplots(figsize=(7, 4.5))
    for name, runs in found.items():
        scores = np.concatenate([run.test["scores"] for run in runs])
        axis.plot(taus, (scores[:, None] >= taus[None, :]).mean(axis=0), label=f"{name} ({len(runs)})")
    axis.set_xlabel("test score tau")
    axis.set_ylabel("fraction of test episodes with score >= tau")
    axis.set_title("Performance profile (100 test episodes per seed)")
    axis.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
