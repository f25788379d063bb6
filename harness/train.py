"""``python -m harness.train EXPERIMENT``: train one seed of an experiment into its run folder."""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path

import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import configure
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from custom_policies.memory import keep_freed_memory
from harness.budget import EpisodeProgressBar, PeriodicEval, budget_callbacks
from harness.build import build_model, check_device, check_replay_memory
from harness.callbacks import EpisodeLogger, EpochLogger, VecEpisodeStates
from harness.config import Experiment, dump_run_config, load_experiment
from harness.envs import make_vec_env
from harness.episodes import MAX_TRAIN_SEED
from harness.errors import ArgumentParser, HarnessError, run_cli
from harness.methods import EXTRACTORS, get_method
from harness.rundir import check_run_dir, default_run_dir, prepare_run_dir, set_status, write_atomic


def heap_batches(config: Experiment) -> bool:
    """Whether ``config``'s trunk asks glibc to keep freed heap blocks (its ``heap_batches``).

    The paper CNN's batches are hundreds of MB: reused heap blocks serve them faster than fresh,
    page-faulting mmaps. Small trunks run slower so: pixel-ppo's update took 1.24x as long, 1.72x
    with stride-2 maps (bench/bench_heap.py, docs/pixel-agent-2026-12-22/), so the setting belongs
    to the trunk, not to pixels.
    """
    return bool(getattr(EXTRACTORS.get(config.policy.get("extractor", "")), "heap_batches", False))


def train(
    config: Experiment,
    seed: int,
    run_dir: Path,
    *,
    force: bool = False,
    progress_bar: bool = True,
    device: str = "cpu",
    callbacks: Sequence[BaseCallback] = (),
) -> Path:
    """Train ``config`` with ``seed`` into ``run_dir`` (config, episodes.csv, model.zip, events, status)."""
    if not 0 <= seed <= MAX_TRAIN_SEED:
        raise HarnessError(
            f"--seed must be in 0..{MAX_TRAIN_SEED} (higher seeds are the test episodes'), got {seed}"
        )
    check_device(device)
    run_dir = Path(run_dir)
    check_run_dir(run_dir, force=force)  # every refusal comes before anything is written
    if heap_batches(config):
        keep_freed_memory()
    env = VecEpisodeStates(make_vec_env(config, seed))
    check_replay_memory(config, env.observation_space)
    model = build_model(config, env, seed, device=device)
    prepare_run_dir(run_dir, force=force)
    write_atomic(run_dir / "config.yaml", dump_run_config(config, seed))
    set_status(run_dir, "running")
    try:
        model.set_logger(configure(str(run_dir), ["tensorboard"]))
        total, stops = budget_callbacks(config)
        hooks = [*stops, *callbacks, EpisodeLogger(run_dir, get_method(config.method), env)]
        if isinstance(model, OnPolicyAlgorithm):
            hooks.append(EpochLogger(run_dir))
        episodes = config.budget.episodes
        if progress_bar and episodes:
            hooks.append(EpisodeProgressBar(episodes))
        model.learn(total, callback=CallbackList(hooks), progress_bar=progress_bar and not episodes)
        model.save(run_dir / "model.zip")
        evaluations = next((h for h in hooks if isinstance(h, PeriodicEval) and h.results), None)
        if evaluations is not None:
            write_atomic(run_dir / "evaluations.csv", evaluations.to_csv())
        model.logger.close()
        env.close()
    except KeyboardInterrupt:
        set_status(run_dir, "failed", "interrupted")
        raise
    except Exception as error:
        set_status(run_dir, "failed", f"{type(error).__name__}: {error}")
        raise
    set_status(run_dir, "done")
    return run_dir


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.train", description=__doc__)
    parser.add_argument(
        "experiment", help="an experiment name (python -m harness.experiments) or a YAML path"
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--run-dir", type=Path, help="output folder (default runs/EXPERIMENT/seed-N)")
    parser.add_overrides("override a config key, e.g. --set algo.learning_rate=1e-3 (repeatable)")
    parser.add_argument(
        "--force",
        action="store_true",
        help="train again over a finished run, or beside other files in a non-empty folder",
    )
    parser.add_argument("--no-test", action="store_true", help="skip the test episodes after training")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--device", default="cpu", help="torch device: cpu (default), cuda or auto")
    parser.add_argument("--threads", type=int, help="torch CPU threads (default: torch's choice)")
    args = parser.parse_args(argv)
    config = load_experiment(args.experiment, args.overrides)
    if args.threads is not None:
        if args.threads < 1:
            raise HarnessError(f"--threads must be at least 1, got {args.threads}")
        th.set_num_threads(args.threads)
    run_dir = args.run_dir or default_run_dir(config.name, args.seed)
    start = time.perf_counter()
    train(config, args.seed, run_dir, force=args.force, progress_bar=not args.no_progress, device=args.device)
    wall = time.perf_counter() - start
    print(f"{config.name} seed {args.seed}: trained in {wall:.1f} s -> {run_dir}")
    if not args.no_test:
        from harness.evaluate import describe, evaluate

        print(f"test: {describe(evaluate(run_dir, device=args.device))}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.train", main))
