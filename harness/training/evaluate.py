"""The test of a finished run: greedy episodes on held-out seeds into test.json (a video for seed 0).

The command is ``python -m harness.evaluate``."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from harness.config.experiment import read_run_config
from harness.config.schema import RENDERERS
from harness.core.errors import HarnessError
from harness.core.tasks import task
from harness.envs.episodes import held_out_seeds, run_episodes
from harness.envs.normalize import FILENAME, ObservationStats
from harness.runfolder.status import read_status, write_atomic
from harness.training.build import check_device
from harness.training.safe_load import load_model


def test_path(run_dir: Path, renderer: str | None = None) -> Path:
    """``test.json``, or ``test-RENDERER.json`` for a test on another renderer than the run's own."""
    return run_dir / (f"test-{renderer}.json" if renderer else "test.json")


def evaluate(
    run_dir: Path,
    episodes: int | None = None,
    video: bool = False,
    device: str = "cpu",
    renderer: str | None = None,
) -> dict[str, Any]:
    """Play the test episodes of a finished run and write ``test.json``.

    :param renderer: play a pixel run's test episodes on this renderer's frames (``pygame`` or
        ``fast``) rather than on the one it trained with; the result then goes to
        ``test-RENDERER.json``, beside the run's own test.json, which stays as it is.
    """
    run_dir = Path(run_dir)
    if not (run_dir / "config.yaml").is_file():
        raise HarnessError(
            f"{run_dir} is not a run folder (no config.yaml); train one with python -m harness.train"
        )
    if read_status(run_dir) != "done" or not (run_dir / "model.zip").is_file():
        raise HarnessError(f"{run_dir} holds no finished run (status {read_status(run_dir)}); train it first")
    config, _ = read_run_config(run_dir / "config.yaml")
    if config.env.normalize and not (run_dir / FILENAME).is_file():
        raise HarnessError(f"{run_dir} trained under VecNormalize but has no {FILENAME}; train it again")
    check_device(device)
    if episodes is not None and episodes <= 0:
        raise HarnessError(f"--episodes must be positive, got {episodes}")
    if renderer is not None:
        if renderer not in RENDERERS:
            raise HarnessError(f"--renderer must be one of {', '.join(RENDERERS)}, got {renderer!r}")
        if not config.pixels:
            raise HarnessError(f"--renderer {renderer}: {run_dir} is a state run; renderers draw pixel runs")
        if renderer == config.env.renderer:
            renderer = None  # the run's own renderer: its own test.json
        elif video:
            raise HarnessError("--video films the run's own test; leave it out with another --renderer")
        else:
            config = dataclasses.replace(config, env=dataclasses.replace(config.env, renderer=renderer))
    episodes = episodes or config.test_episodes
    model = load_model(config, run_dir / "model.zip", device=device)
    seeds = held_out_seeds(episodes)
    normalize = ObservationStats.read(run_dir) if config.env.normalize else None
    scores = run_episodes(model, config, seeds, run_dir / "videos" if video else None, normalize=normalize)
    found = task(config.env.id)
    kind = int if found.paper else float  # CartPole's scores are lengths
    result = {
        "mean": float(np.mean(scores)),
        "std": float(np.std(scores)),
        "min": kind(np.min(scores)),
        "max": kind(np.max(scores)),
        "scores": scores,
        "episodes": episodes,
        "seeds": seeds,
        "paper_score": config.paper_score,
        "threshold": found.threshold,  # the spec's reward_threshold: a mean at least this solves the task
        **({"renderer": config.env.renderer} if config.pixels else {}),
    }
    write_atomic(test_path(run_dir, renderer), json.dumps(result, indent=1) + "\n")
    return result


def describe(result: dict[str, Any]) -> str:
    """One line: mean ± std over the test episodes, min and max, the paper's score."""
    return (
        f"{result['mean']:.2f} ± {result['std']:.2f} over {result['episodes']} episodes "
        f"(min {result['min']}, max {result['max']}; paper {result['paper_score']})"
    )
