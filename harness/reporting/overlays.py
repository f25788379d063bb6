"""Figures that compare methods: learning curves of each family on shared axes (env steps and wall
seconds), and an rliable-style interval plot of the test scores with the probability of improvement.

Each function returns its plotted data as a table (the report writes it as a CSV beside the PNG).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from harness.core.stats import (
    bootstrap_band,
    iqm,
    iqm_ci,
    mean_ci,
    probability_of_improvement,
    probability_of_improvement_ci,
)
from harness.reporting.figures import band_rows, styles
from harness.runfolder.data import RunData

FAMILIES = ("DQN family", "PPO family", "zoo rows", "tuned rows", "pixels")
VALUE_BASED = ("dqn", "dqn-target", "ddqn", "dueling-ddqn", "sb3-dqn", "qrdqn")
AXES = {"timesteps": "env steps", "wall_s": "training wall seconds"}
GRID = 200
SMOOTH = 10  # training episodes in the rolling mean of the score


def family(run: RunData) -> str:
    """Which overlay panel an experiment belongs to, from its config as written."""
    config = run.config
    if (config.get("env") or {}).get("observation") == "pixels":
        return "pixels"
    group = config.get("group")
    if group == "tuned":
        return "tuned rows"
    if group == "zoo":
        return "zoo rows"
    return "DQN family" if run.method in VALUE_BASED else "PPO family"


def _on_grid(frame: pd.DataFrame, x: str, y: str, grid: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """``y`` as a step function of ``x`` on ``grid``: the latest value at or before each point, NaN
    before the first and after the run's last point."""
    xs, ys = frame[x].to_numpy(float), frame[y].to_numpy(float)
    index = np.searchsorted(xs, grid, side="right") - 1
    values = np.where(index >= 0, ys[np.clip(index, 0, None)], np.nan)
    return np.where(grid > xs[-1], np.nan, values)


def overlay_curves(found: dict[str, list[RunData]], path: Path) -> pd.DataFrame:
    """Rows: the method families present; columns: env steps and wall seconds. Each experiment's
    training score (rolling mean of 10 episodes) and, where the run has them, its periodic greedy
    evaluations: mean over seeds with a 95% bootstrap band in [0, 500]; the paper's score dashed."""
    style = styles(list(found))
    groups: dict[str, list[str]] = {}
    for name, runs in found.items():
        groups.setdefault(family(runs[0]), []).append(name)
    present = [f for f in FAMILIES if f in groups]
    figure, axes = plt.subplots(len(present), 2, figsize=(12, 3.6 * len(present)), squeeze=False)
    tables = []
    for row, fam in zip(axes, present, strict=True):
        for axis, x in zip(row, AXES, strict=True):
            end = max(run.episodes[x].iloc[-1] for name in groups[fam] for run in found[name])
            grid = np.linspace(0, end, GRID)
            for name in groups[fam]:
                runs, line = found[name], {k: v for k, v in style[name].items() if k != "marker"}
                smoothed = [
                    run.episodes.assign(score=run.episodes["score"].rolling(SMOOTH, 1).mean()) for run in runs
                ]
                curves = np.array([_on_grid(frame, x, "score", grid) for frame in smoothed])
                mean, low, high = bootstrap_band(curves, 0.0, 500.0)
                axis.plot(grid, mean, label=name, linewidth=1.3, **line)
                axis.fill_between(grid, low, high, alpha=0.15, color=line["color"], linewidth=0)
                tables.append(band_rows(name, f"{fam}|{x}|training score", grid, mean, low, high))
                evaluated = [
                    run.evaluations for run in runs if run.evaluations is not None and len(run.evaluations)
                ]
                if evaluated:
                    evals = np.array([_on_grid(frame, x, "mean", grid) for frame in evaluated])
                    mean, low, high = bootstrap_band(evals, 0.0, 500.0)
                    axis.plot(
                        grid,
                        mean,
                        color=line["color"],
                        linestyle=":",
                        linewidth=2,
                        label=f"{name} (greedy eval)",
                    )
                    tables.append(band_rows(name, f"{fam}|{x}|greedy evaluation", grid, mean, low, high))
                paper = runs[0].paper_score
                if paper is not None:
                    axis.axhline(paper, color=line["color"], linestyle="--", linewidth=0.9, alpha=0.8)
                    tables.append(band_rows(name, f"{fam}|{x}|paper", [np.nan], [paper], [paper], [paper]))
            axis.set_ylim(0, 510)
            axis.set_xlabel(AXES[x], fontsize=8)
            axis.set_ylabel("training score (10-episode mean)", fontsize=8)
            axis.set_title(f"{fam}: score against {AXES[x]} (dashed: the paper's score)", fontsize=9)
            axis.tick_params(labelsize=7)
            axis.legend(fontsize=6, ncol=2, loc="lower right")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return pd.concat(tables, ignore_index=True)


def improvement_pairs(found: dict[str, list[RunData]]) -> list[tuple[str, str]]:
    """(row, baseline) for each baseline a row's config names and the report has runs of."""
    pairs = []
    for name, runs in found.items():
        for baseline in runs[0].config.get("baselines") or []:
            if baseline in found:
                pairs.append((name, str(baseline)))
    return pairs


def aggregate(found: dict[str, list[RunData]], path: Path) -> pd.DataFrame:
    """Left: each experiment's mean and IQM test score over seeds with 95% bootstrap CIs, the paper's
    single-run score as a cross. Right: P(row > baseline) for each tuned row and its baselines."""
    names = list(found)
    style = styles(names)
    pairs = improvement_pairs(found)
    width = 2 if pairs else 1
    figure, axes = plt.subplots(1, width, figsize=(6 * width, 0.42 * len(names) + 1.5), squeeze=False)
    left = axes[0][0]
    rows = []
    for y, name in enumerate(names):
        scores = np.array([run.test["mean"] for run in found[name]], dtype=float)
        for offset, (label, value, (low, high)) in enumerate(
            (("mean", scores.mean(), mean_ci(scores)), ("IQM", iqm(scores), iqm_ci(scores)))
        ):
            shown = (value, value) if np.isnan(low) else (low, high)
            left.errorbar(
                value,
                y + 0.18 * (offset - 0.5),
                xerr=[[value - shown[0]], [shown[1] - value]],
                color=style[name]["color"],
                marker="o" if label == "mean" else "s",
                markersize=4,
                capsize=2,
                linestyle="none",
                label=label if y == 0 else None,
            )
            rows.append(
                {"experiment": name, "series": label, "x": np.nan, "mean": value, "low": low, "high": high}
            )
        paper = found[name][0].paper_score
        if paper is not None:
            left.plot(paper, y, marker="x", color="black", markersize=7, label="paper" if y == 0 else None)
            rows.append(
                {
                    "experiment": name,
                    "series": "paper",
                    "x": np.nan,
                    "mean": paper,
                    "low": paper,
                    "high": paper,
                }
            )
    left.set_yticks(range(len(names)), names, fontsize=7)
    left.invert_yaxis()
    left.set_xlim(-5, 510)
    left.set_xlabel("test score over seeds (circle: mean, square: IQM; bars: 95% bootstrap CI)", fontsize=8)
    left.legend(fontsize=7, loc="lower left")
    if pairs:
        right = axes[0][1]
        for y, (row, baseline) in enumerate(pairs):
            x = np.array([run.test["mean"] for run in found[row]], dtype=float)
            b = np.array([run.test["mean"] for run in found[baseline]], dtype=float)
            value, (low, high) = probability_of_improvement(x, b), probability_of_improvement_ci(x, b)
            shown = (value, value) if np.isnan(low) else (low, high)
            xerr = [[value - shown[0]], [shown[1] - value]]
            right.errorbar(
                value, y, xerr=xerr, color=style[row]["color"], marker="o", capsize=3, linestyle="none"
            )
            rows.append(
                {
                    "experiment": row,
                    "series": f"P(> {baseline})",
                    "x": np.nan,
                    "mean": value,
                    "low": low,
                    "high": high,
                }
            )
        right.axvline(0.5, color="grey", linestyle="--", linewidth=0.8)
        right.set_yticks(range(len(pairs)), [f"{r} > {b}" for r, b in pairs], fontsize=7)
        right.invert_yaxis()
        right.set_xlim(0, 1)
        right.set_xlabel("probability of improvement over seeds (95% bootstrap CI)", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return pd.DataFrame(rows)
