"""results/ from run folders: summary.csv, RESULTS.md and the figures, from plain files only.

The command is ``python -m harness.report``."""

from __future__ import annotations

import os
import sys
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.core.errors import HarnessError
from harness.core.stats import SOLVED, iqm, mean_ci
from harness.core.tasks import PAPER_TASK
from harness.reporting.tasks import task_markdown
from harness.reporting.versions import versions_text
from harness.runfolder.data import DamagedRun, RunData, finished_runs, read_test, test_episodes_text
from harness.runfolder.status import RUNS_DIR, write_atomic

RESULTS_DIR = Path("results")
CURVES = ("loss", "score", "q_value", "reward", "accuracy")  # the paper's figures 2-11
SUMMARY_COLUMNS = (
    "experiment",
    "task",
    "method",
    "paper_score",
    "seeds",
    "mean",
    "ci_low",
    "ci_high",
    "iqm",
    "per_seed",
    "frac_500",
    "episodes_to_500",
    "timesteps_to_500",
    "wall_s_to_500",
    "reached_500",
    "threshold",
    "solved",
    "wall_s",
)


def first_500(episodes: pd.DataFrame) -> tuple[int, int, float] | None:
    """(episode, timesteps, training wall seconds) of the first training episode that scored 500."""
    hits = episodes[episodes["score"] >= 500]
    if hits.empty:
        return None
    first = hits.iloc[0]
    return int(first["episode"]), int(first["timesteps"]), float(first["wall_s"])


def _final_walls(runs: list[RunData]) -> list[float]:
    """Each run's training wall seconds: its last episode's (evaluations during training included)."""
    return [float(run.episodes["wall_s"].iloc[-1]) for run in runs]


def summarise(name: str, runs: list[RunData]) -> dict[str, Any]:
    """One summary row: test means over seeds with their CI and IQM, seeds that solve the task (the
    spec's reward_threshold), and on CartPole the seeds at 500 and the time to the first 500."""
    scores = np.array([run.test["mean"] for run in runs], dtype=float)
    low, high = mean_ci(scores)
    paper, threshold = runs[0].env_id == PAPER_TASK, runs[0].threshold
    reached = [hit for run in runs if (hit := first_500(run.episodes))] if paper else []
    return {
        "experiment": name,
        "task": runs[0].env_id,
        "method": runs[0].method,
        "paper_score": runs[0].paper_score,
        "seeds": len(runs),
        "mean": float(scores.mean()),
        "ci_low": low,
        "ci_high": high,
        "iqm": iqm(scores),
        "per_seed": " ".join(f"{s:.1f}" for s in scores),
        "frac_500": float(np.mean(scores >= 500)) if paper else None,
        "episodes_to_500": float(np.mean([hit[0] for hit in reached])) if reached else None,
        "timesteps_to_500": float(np.mean([hit[1] for hit in reached])) if reached else None,
        "wall_s_to_500": float(np.mean([hit[2] for hit in reached])) if reached else None,
        "reached_500": len(reached) if paper else None,
        "threshold": threshold,
        "solved": None if threshold is None else int(np.sum(scores >= threshold)),
        "wall_s": float(np.mean(_final_walls(runs))),
    }


def _median_wall(runs: list[RunData]) -> float:
    """Median training wall seconds of the runs (evaluations during training included)."""
    return float(np.median(_final_walls(runs)))


def tuned_markdown(summary: pd.DataFrame, found: dict[str, list[RunData]]) -> list[str]:
    """The tuned table: each tuned row beside its faithful (paper) and zoo baselines, with seeds that
    solve CartPole (test mean >= 475) and the median training wall time against the zoo row's."""
    rows = summary.set_index("experiment")
    tuned = [name for name in rows.index if found[name][0].config.get("group") == "tuned"]
    if not tuned:
        return []

    def ci(name: str | None) -> str:
        if name is None:
            return "-"
        row = rows.loc[name]
        return f"{name} {row['mean']:.1f} [{_fmt(row['ci_low'])}, {_fmt(row['ci_high'])}]"

    def baseline(name: str, group: str) -> str | None:
        names = found[name][0].config.get("baselines") or []
        return next((b for b in names if b in found and found[b][0].config.get("group") == group), None)

    lines = [
        "## Tuned rows",
        "",
        f"Each tuned row beside the faithful row its study started from and the zoo row it is compared "
        f"with. Solved: a seed's test mean >= {SOLVED:.0f} (gymnasium's threshold). Wall: median training "
        "seconds a run (evaluations during training included).",
        "",
        "| tuned row | paper | faithful row [95% CI] | tuned [95% CI] | IQM | seeds solved | per-seed "
        "| zoo row [95% CI] | wall s tuned / zoo | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in tuned:
        faithful, zoo = baseline(name, "paper"), baseline(name, "zoo")
        scores = [run.test["mean"] for run in found[name]]
        wall = _median_wall(found[name])
        zoo_wall = _median_wall(found[zoo]) if zoo else None
        paper = rows.loc[faithful]["paper_score"] if faithful else None
        lines.append(
            f"| {name} | {_fmt(paper, 2)} | {ci(faithful)} | {ci(name)} | {rows.loc[name]['iqm']:.1f} "
            f"| {sum(s >= SOLVED for s in scores)}/{len(scores)} | {rows.loc[name]['per_seed']} | {ci(zoo)} "
            f"| {wall:.0f} / {_fmt(zoo_wall, 0)} | {_fmt(wall / zoo_wall if zoo_wall else None, 2)} |"
        )
    return [*lines, ""]


def renderers_markdown(found: dict[str, list[RunData]]) -> list[str]:
    """Runs trained on the fast renderer, tested on its frames and again on pygame's
    (test-pygame.json, which harness.reproduce writes for them): per seed, both test means."""
    lines = []
    for name, runs in found.items():
        for run in runs:
            path = run.run_dir / "test-pygame.json"
            if not path.is_file():  # never tested on pygame's frames
                continue
            try:
                pygame = read_test(path)
            except (DamagedRun, OSError) as error:
                print(f"warning: {path} left out of the report: {error}", file=sys.stderr)
                continue
            own, wall = run.test, _final_walls([run])[0]
            if pygame.get("seeds") != own.get("seeds"):
                print(f"warning: {path} left out of the report: not the seeds of test.json", file=sys.stderr)
                continue
            lines.append(
                f"| {name} | {run.seed} | {own['mean']:.1f} ± {_fmt(own.get('std'))} "
                f"| {pygame['mean']:.1f} ± {_fmt(pygame.get('std'))} | {wall / 60:.1f} |"
            )
    if not lines:
        return []
    return [
        "## Pixel runs on both renderers",
        "",
        "Trained on the fast renderer's frames; the same model's test episodes (the same seeds) played "
        "on the fast renderer's frames and on pygame's (render() + PixelObservation).",
        "",
        "| experiment | seed | test, fast frames (mean ± std) | test, pygame frames | training min |",
        "|---|---|---|---|---|",
        *lines,
        "",
    ]


def _fmt(value: Any, digits: int = 1) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def _counts(found: dict[str, list[RunData]]) -> tuple[str, str]:
    """The test episodes per run and the seeds per experiment, as the run folders say."""
    seeds = sorted({len(group) for group in found.values()})
    seed_text = f"{seeds[0]} to {seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    return test_episodes_text(found), seed_text


CAPTIONS = {
    "overlay_curves": "Training score of each method family on shared axes, against env steps and wall "
    "seconds: mean over seeds, 95% bootstrap band in [0, 500], the paper's score dashed.",
    "aggregate": "Test score over seeds ({episodes} greedy episodes a run): mean and IQM with 95% bootstrap "
    "CIs, the paper's single run as a cross; right: probability of improvement of each tuned row over its "
    "baselines.",
    "performance_profile": "Share of all test episodes ({episodes} a run, {seeds} seeds) scoring at least "
    "tau: the further right a line stays high, the better; dotted: solved (475).",
    "curve": "The paper's {metric} figure: per training episode, mean over seeds with a 95% bootstrap band "
    "clipped to the metric's range, one panel per experiment in the table's order{extra}.",
}
EXTRA = {
    "score": f"; the paper's score dashed, solved ({SOLVED:g}) dotted",
    "loss": "; PPO rows: policy and value loss per update",
}


def write_figures(found: dict[str, list[RunData]], figures: Path) -> list[tuple[str, str]]:
    """Every figure as a PNG with its plotted data as a CSV beside it; returns (file, caption) pairs."""
    from harness.reporting.figures import (  # matplotlib only when reporting
        learning_curves,
        performance_profile,
    )
    from harness.reporting.overlays import aggregate, overlay_curves

    figures.mkdir(parents=True, exist_ok=True)
    episodes, seeds = _counts(found)
    captions = []
    profile = partial(performance_profile, solved=SOLVED)
    for stem, draw in (
        ("overlay_curves", overlay_curves),
        ("aggregate", aggregate),
        ("performance_profile", profile),
    ):
        write_atomic(figures / f"{stem}.csv", draw(found, figures / f"{stem}.png").to_csv(index=False))
        captions.append((f"{stem}.png", CAPTIONS[stem].format(episodes=episodes, seeds=seeds)))
    for metric in CURVES:
        table = learning_curves(
            found, metric, figures / f"{metric}.png", solved=SOLVED if metric == "score" else None
        )
        write_atomic(figures / f"{metric}.csv", table.to_csv(index=False))
        captions.append(
            (f"{metric}.png", CAPTIONS["curve"].format(metric=metric, extra=EXTRA.get(metric, "")))
        )
    return captions


def results_markdown(
    summary: pd.DataFrame, found: dict[str, list[RunData]], results_dir: Path, figures: list[tuple[str, str]]
) -> str:
    """RESULTS.md: the CartPole rows (the paper's table, the tuned rows, the pixel runs, the figures),
    then a section per other task (harness.reporting.tasks)."""
    paper = summary[summary["task"] == PAPER_TASK]
    lines = ["# Results", ""]
    if not paper.empty:
        if len(paper) < len(summary):  # other tasks follow: CartPole's section gets its heading
            lines += [f"## {PAPER_TASK}, the paper's task", ""]
        lines += _cartpole_markdown(paper, {n: found[n] for n in paper["experiment"]}, results_dir, figures)
    for env_id in dict.fromkeys(summary["task"]):
        if env_id != PAPER_TASK:
            rows = summary[summary["task"] == env_id]
            names = {n: found[n] for n in rows["experiment"]}
            lines += task_markdown(env_id, names, rows, results_dir / "figures")
    lines += ["Package versions and the CPU of this report's environment: [versions.txt](versions.txt).", ""]
    return "\n".join(lines)


def _cartpole_markdown(
    summary: pd.DataFrame, found: dict[str, list[RunData]], results_dir: Path, figures: list[tuple[str, str]]
) -> list[str]:
    episodes, seeds = _counts(found)
    lines = [
        f"Test score: mean over seeds of each run's {episodes} greedy test episodes ({seeds} seeds an "
        "experiment, as the run folders hold); CI: 95% percentile bootstrap over seeds; IQM: interquartile "
        "mean over seeds. To 500: the first training episode scoring 500 (mean over the seeds that "
        "reached it).",
        "",
        "| experiment | paper | ours (mean) | 95% CI | IQM | seeds at 500 | per-seed | episodes to 500 "
        "| timesteps to 500 | wall s to 500 | wall s/run | video |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in summary.to_dict("records"):
        first = found[row["experiment"]][0]
        videos = sorted((first.run_dir / "videos").glob("*.mp4"))
        video = f"[seed {first.seed}]({os.path.relpath(videos[0], results_dir)})" if videos else "-"
        lines.append(
            f"| {row['experiment']} | {_fmt(row['paper_score'], 2)} | {row['mean']:.1f} "
            f"| [{_fmt(row['ci_low'])}, {_fmt(row['ci_high'])}] | {row['iqm']:.1f} "
            f"| {round(row['frac_500'] * row['seeds'])}/{row['seeds']} | {row['per_seed']} "
            f"| {_fmt(row['episodes_to_500'], 0)} ({row['reached_500']}/{row['seeds']}) "
            f"| {_fmt(row['timesteps_to_500'], 0)} | {_fmt(row['wall_s_to_500'], 1)} | {row['wall_s']:.0f} "
            f"| {video} |"
        )
    lines += ["", *tuned_markdown(summary, found), *renderers_markdown(found), "## Figures", ""]
    for name, caption in figures:
        lines += [
            f"![{name}](figures/{name})",
            "",
            f"{caption} Data: [figures/{name[:-4]}.csv](figures/{name[:-4]}.csv).",
            "",
        ]
    return lines


def report(runs_dir: Path = RUNS_DIR, results_dir: Path = RESULTS_DIR, warn: bool = True) -> pd.DataFrame:
    """Write summary.csv, RESULTS.md and figures/ for every finished, tested run under ``runs_dir``.

    A damaged run folder is left out with a one-line warning on stderr (``warn``).
    """
    runs_dir, results_dir = Path(runs_dir), Path(results_dir)
    if not runs_dir.is_dir():
        raise HarnessError(f"{runs_dir} does not exist; train something first (make reproduce)")
    if results_dir.exists() and not results_dir.is_dir():
        raise HarnessError(f"{results_dir} is a file; give --out a folder")
    found, damaged = finished_runs(runs_dir)
    if not found:
        if damaged:
            raise HarnessError(
                f"{runs_dir} holds no readable finished run; {len(damaged)} damaged, e.g. {damaged[0]}"
            )
        raise HarnessError(f"{runs_dir} holds no finished, tested runs; run make reproduce first")
    summary = pd.DataFrame([summarise(name, runs) for name, runs in found.items()], columns=SUMMARY_COLUMNS)
    # CartPole first, then the other tasks; on each the paper's experiments first, then the rest; the
    # rows' order does not depend on the folders'.
    summary["_task"] = summary["task"] != PAPER_TASK
    summary["_paper"] = summary["paper_score"].isna()
    order = ["_task", "task", "_paper", "experiment"]
    summary = summary.sort_values(order).drop(columns=["_task", "_paper"]).reset_index(drop=True)
    found = {name: found[name] for name in summary["experiment"]}  # figure panels in the table's order
    cartpole = {name: runs for name, runs in found.items() if runs[0].env_id == PAPER_TASK}
    results_dir.mkdir(parents=True, exist_ok=True)
    figures = write_figures(cartpole, results_dir / "figures") if cartpole else []
    write_atomic(results_dir / "summary.csv", summary.to_csv(index=False))
    write_atomic(results_dir / "versions.txt", versions_text())
    write_atomic(results_dir / "RESULTS.md", results_markdown(summary, found, results_dir, figures))
    for line in damaged if warn else []:
        sys.stderr.write(f"warning: {line}\n")
    return summary
