"""The paper's figures 2-11 (one panel per experiment, in the table's order) and the performance
profile, with one line style per experiment shared by every figure. Each figure's plotted data is
returned as a table; the report writes it as a CSV beside the PNG."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from harness.core.stats import bootstrap_band
from harness.runfolder.data import RunData, test_episodes_text

LABELS = {
    "loss": "TD loss (Keras MSE) / PPO losses (symlog)",
    "score": "score (steps)",
    "q_value": "mean max-Q / value",
    "reward": "shaped reward",
    "accuracy": "accuracy",
}
# Each metric's range: bands are clipped to it (a score is never below 0 or above 500).
RANGES = {
    "score": (0.0, 500.0),
    "accuracy": (0.0, 1.0),
    "loss": (0.0, math.inf),
    "reward": (-100.0, 500.0),
    "q_value": (-math.inf, math.inf),
    "policy_loss": (-math.inf, math.inf),
    "value_loss": (0.0, math.inf),
}
COLORS = tuple(f"C{i}" for i in range(10))  # matplotlib's default cycle: tab10
LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")


def line_style(index: int) -> dict[str, Any]:
    """The ``index``-th experiment's colour, line style and marker: 40 distinct (colour, line) pairs."""
    return {
        "color": COLORS[index % len(COLORS)],
        "linestyle": LINESTYLES[(index // len(COLORS)) % len(LINESTYLES)],
        "marker": MARKERS[(index // len(COLORS) + index) % len(MARKERS)],
    }


def styles(names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """One style per experiment, in the table's order, the same in every figure."""
    return {name: line_style(index) for index, name in enumerate(names)}


def band_rows(experiment: str, series: str, x: Any, mean: Any, low: Any, high: Any) -> pd.DataFrame:
    return pd.DataFrame(
        {"experiment": experiment, "series": series, "x": x, "mean": mean, "low": low, "high": high}
    )


def _episode_curves(runs: list[RunData], metric: str) -> pd.DataFrame:
    """``metric`` per training episode (rows) and seed (columns); a seed that stopped earlier is NaN."""
    return pd.concat({run.seed: run.episodes.set_index("episode")[metric] for run in runs}, axis=1).astype(
        float
    )


def _epoch_curves(runs: list[RunData], column: str) -> pd.DataFrame | None:
    frames = {run.seed: run.epochs.set_index("epoch")[column] for run in runs if run.epochs is not None}
    if not frames:
        return None
    curves = pd.concat(frames, axis=1).astype(float)
    return None if curves.notna().sum().sum() == 0 else curves


def _plot_band(
    axis: Any, data: pd.DataFrame, style: dict[str, Any], limits: tuple[float, float], label: str
) -> Any:
    mean, low, high = bootstrap_band(data.to_numpy().T, *limits)
    line = {k: v for k, v in style.items() if k != "marker"}
    axis.plot(data.index, mean, linewidth=1.2, label=label, **line)
    axis.fill_between(data.index, low, high, alpha=0.2, color=style["color"], linewidth=0)
    return mean, low, high


def learning_curves(
    found: dict[str, list[RunData]],
    metric: str,
    path: Path,
    limits: tuple[float, float] | None = None,
    solved: float | None = None,
    label: str | None = None,
) -> pd.DataFrame:
    """One panel per experiment: ``metric`` per training episode, mean and 95% bootstrap band over
    seeds clipped to the metric's range; the paper's score as a dashed line on the score figure; for
    the loss of an on-policy method, its policy and value losses per epoch.

    :param limits: the metric's range, where it is not CartPole's (:data:`RANGES`).
    :param solved: the task's reward threshold, drawn as a dotted line.
    :param label: the y axis's label, where it is not CartPole's (:data:`LABELS`).
    """
    names = list(found)
    style = styles(names)
    columns = min(4, len(names))
    rows = math.ceil(len(names) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4 * columns, 3 * rows), squeeze=False)
    tables = []
    for axis, name in zip(axes.flat, names, strict=False):
        runs = found[name]
        curves, xlabel = _episode_curves(runs, metric), "training episode"
        on_policy = ("policy_loss", "value_loss") if metric == "loss" else ()
        epochs = {column: _epoch_curves(runs, column) for column in on_policy}
        if curves.notna().sum().sum() > 0:
            mean, low, high = _plot_band(axis, curves, style[name], limits or RANGES[metric], metric)
            tables.append(band_rows(name, metric, curves.index, mean, low, high))
        elif any(data is not None for data in epochs.values()):
            xlabel = "epoch (update)"
            for column, linestyle in (("policy_loss", "-"), ("value_loss", "--")):
                if (data := epochs[column]) is not None:
                    own = {**style[name], "linestyle": linestyle}
                    mean, low, high = _plot_band(axis, data, own, RANGES[column], column.replace("_", " "))
                    tables.append(band_rows(name, column, data.index, mean, low, high))
            axis.legend(fontsize=7)
        else:
            axis.text(0.5, 0.5, f"{metric}: not logged", ha="center", va="center", transform=axis.transAxes)
        paper = runs[0].paper_score
        if metric == "score" and paper is not None:
            axis.axhline(paper, color=style[name]["color"], linestyle="--", linewidth=1, label="paper")
            axis.legend(fontsize=7)
            tables.append(band_rows(name, "paper", [np.nan], [paper], [paper], [paper]))
        if solved is not None:
            axis.axhline(solved, color="black", linestyle=":", linewidth=1, label=f"solved ({solved:g})")
            axis.legend(fontsize=7)
        axis.set_title(f"{name} ({len(runs)} seed{'s' if len(runs) > 1 else ''})", fontsize=9)
        if metric == "loss":
            axis.set_yscale("symlog", linthresh=1.0)  # TD losses spike by orders of magnitude
        axis.set_xlabel(xlabel, fontsize=8)
        axis.set_ylabel(label or LABELS.get(metric, metric), fontsize=8)
        axis.tick_params(labelsize=7)
    for axis in list(axes.flat)[len(names) :]:
        axis.set_visible(False)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return pd.concat(tables, ignore_index=True) if tables else band_rows("", "", [], [], [], [])


def performance_profile(
    found: dict[str, list[RunData]], path: Path, solved: float | None = None, by_length: bool = True
) -> pd.DataFrame:
    """Fraction of test episodes (all seeds pooled) scoring at least tau, for tau in 0..500 on CartPole
    (``by_length``), else over the range of the scores; the task's threshold ``solved`` dotted."""
    pooled = np.concatenate([run.test["scores"] for runs in found.values() for run in runs])
    taus = np.linspace(0, 500, 101) if by_length else np.linspace(pooled.min(), pooled.max(), 101)
    style = styles(list(found))
    figure, axis = plt.subplots(figsize=(8, 5))
    tables = []
    for name, runs in found.items():
        scores = np.concatenate([run.test["scores"] for run in runs])
        fraction = (scores[:, None] >= taus[None, :]).mean(axis=0)
        axis.plot(taus, fraction, label=f"{name} ({len(runs)})", markevery=10, markersize=4, **style[name])
        tables.append(band_rows(name, "fraction", taus, fraction, fraction, fraction))
    if solved is not None:
        axis.axvline(solved, color="black", linestyle=":", linewidth=1, label=f"solved ({solved:g})")
    axis.set_xlabel("test score tau")
    axis.set_ylabel("fraction of test episodes with score >= tau")
    axis.set_title(
        f"Performance profile ({test_episodes_text(found)} test episodes per seed; seeds in brackets)"
    )
    axis.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return pd.concat(tables, ignore_index=True)
