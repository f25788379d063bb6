"""The report's section for a task other than CartPole: its rows' test returns with CIs, the zoo rows
against rl-zoo3's published scores, the paper's question asked again on that task, and its figures.

The paper's question is whether Double DQN beats DQN, whether Dueling beats Double DQN, and whether PPO
beats them all. On each task it is answered by the paper's methods with the v2 settings (the rows of
group ``paper``, told apart by their method), as a ranking by mean test return with 95% bootstrap CIs
and as probabilities of improvement over seeds (:func:`~harness.core.stats.probability_of_improvement`).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.core.stats import mean_ci, probability_of_improvement, probability_of_improvement_ci
from harness.core.tasks import short_name
from harness.runfolder.data import RunData
from harness.runfolder.status import write_atomic

# The paper's question as (row, baseline) pairs of methods: P(row's seed > baseline's seed).
QUESTION = (
    ("ddqn", "dqn"),
    ("dueling-ddqn", "ddqn"),
    ("ppo", "dueling-ddqn"),
    ("ppo", "ddqn"),
    ("ppo", "dqn"),
)
PUBLISHED = re.compile(r":\s*(-?\d+(?:\.\d+)?)\s*\+-\s*(\d+(?:\.\d+)?)")


def published(runs: list[RunData]) -> tuple[float, float] | None:
    """rl-zoo3's published (mean, std) for a zoo row, from its provenance's ``benchmark`` line."""
    line = str((runs[0].config.get("provenance") or {}).get("benchmark", ""))
    match = PUBLISHED.search(line)
    return (float(match.group(1)), float(match.group(2))) if match else None


def _means(runs: list[RunData]) -> np.ndarray[Any, Any]:
    return np.array([run.test["mean"] for run in runs], dtype=float)


def _fmt(value: float | None) -> str:
    return "-" if value is None or np.isnan(value) else f"{value:.1f}"


def rows_table(found: dict[str, list[RunData]], summary: pd.DataFrame) -> list[str]:
    """Every row of the task: mean [CI], IQM, seeds solved (the summary's), per-seed, the zoo's published
    score and how many seeds reach it within its stated spread (a test mean >= published mean - std),
    wall."""
    lines = [
        "| experiment | group | ours (mean) [95% CI] | IQM | seeds solved | per-seed | rl-zoo3 published "
        "| seeds within its spread | wall s/run |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in summary.to_dict("records"):
        runs, means = found[row["experiment"]], _means(found[row["experiment"]])
        zoo = published(runs)
        within = f"{int(np.sum(means >= zoo[0] - zoo[1]))}/{len(means)}" if zoo else "-"
        solved = "-" if pd.isna(row["solved"]) else f"{int(row['solved'])}/{row['seeds']}"
        lines.append(
            f"| {row['experiment']} | {runs[0].config.get('group', '-')} | {row['mean']:.1f} "
            f"[{_fmt(row['ci_low'])}, {_fmt(row['ci_high'])}] | {row['iqm']:.1f} | {solved} "
            f"| {row['per_seed']} | {f'{zoo[0]:.1f} ± {zoo[1]:.1f}' if zoo else '-'} | {within} "
            f"| {row['wall_s']:.0f} |"
        )
    return lines


def question(found: dict[str, list[RunData]]) -> list[str]:
    """The paper's methods on this task: ranked by mean test return, then P(row > baseline)."""
    paper = {runs[0].method: name for name, runs in found.items() if runs[0].config.get("group") == "paper"}
    if not paper:
        return []
    ranked = sorted(paper.values(), key=lambda name: -_means(found[name]).mean())
    lines = ["Ranking of the paper's methods by mean test return (95% bootstrap CI over seeds):", ""]
    for place, name in enumerate(ranked, 1):
        means = _means(found[name])
        low, high = mean_ci(means)
        lines.append(
            f"{place}. {name} ({found[name][0].method}): {means.mean():.1f} [{_fmt(low)}, {_fmt(high)}]"
        )
    lines += ["", "| question | P(row > baseline) [95% CI] |", "|---|---|"]
    for row, baseline in QUESTION:
        if row in paper and baseline in paper:
            x, y = _means(found[paper[row]]), _means(found[paper[baseline]])
            low, high = probability_of_improvement_ci(x, y)
            ci = "-" if np.isnan(low) else f"[{low:.2f}, {high:.2f}]"
            lines.append(
                f"| {paper[row]} > {paper[baseline]} | {probability_of_improvement(x, y):.2f} {ci} |"
            )
    return [*lines, ""]


def task_figures(
    found: dict[str, list[RunData]], threshold: float | None, folder: Path
) -> list[tuple[str, str]]:
    """The task's training-return curves and performance profile, the solved line drawn; (file, caption)."""
    from harness.reporting.figures import learning_curves, performance_profile  # matplotlib when reporting

    folder.mkdir(parents=True, exist_ok=True)
    curves = learning_curves(
        found, "score", folder / "score.png", (-np.inf, np.inf), threshold, "episode return"
    )
    write_atomic(folder / "score.csv", curves.to_csv(index=False))
    profile = performance_profile(found, folder / "performance_profile.png", threshold, by_length=False)
    write_atomic(folder / "performance_profile.csv", profile.to_csv(index=False))
    return [
        (
            "score.png",
            "Training return per episode: mean over seeds with a 95% bootstrap band; dotted: solved.",
        ),
        (
            "performance_profile.png",
            "Share of all test episodes with a return of at least tau; dotted: solved.",
        ),
    ]


def task_markdown(
    env_id: str, found: dict[str, list[RunData]], summary: pd.DataFrame, figures: Path
) -> list[str]:
    """The section of RESULTS.md for ``env_id`` (figures written under ``figures``/TASK/)."""
    short, solved = short_name(env_id), next(iter(found.values()))[0].threshold
    threshold = "no reward_threshold" if solved is None else f"{solved:g}"  # the task's: one per section
    lines = [
        f"## {env_id}",
        "",
        f"Test score: the mean return of each run's greedy test episodes; solved: a seed whose test mean "
        f"reaches the spec's reward_threshold ({threshold}). rl-zoo3 published: the zoo's benchmark.md "
        "(one trained agent, mean ± std over its evaluation episodes).",
        "",
        *rows_table(found, summary),
        "",
        "### The paper's question",
        "",
        *question(found),
    ]
    for name, caption in task_figures(found, solved, figures / short):
        lines += [
            f"![{short} {name}](figures/{short}/{name})",
            "",
            f"{caption} Data: figures/{short}/{name[:-4]}.csv.",
            "",
        ]
    return lines
