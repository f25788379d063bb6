"""One training run: an experiment and a seed into a run folder (config.yaml, episodes.csv, model.zip, ...).

The command is ``python -m harness.train``."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import configure
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from custom_policies.speed.memory import keep_freed_memory
from harness.config.experiment import Experiment, dump_run_config
from harness.config.methods import EXTRACTORS, get_method
from harness.core.errors import HarnessError
from harness.core.tasks import PAPER_TASK
from harness.envs.episodes import MAX_TRAIN_SEED
from harness.envs.make import make_vec_env
from harness.envs.normalize import FILENAME, ObservationStats
from harness.runfolder.status import check_run_dir, prepare_run_dir, set_status, write_atomic
from harness.training.budget import EpisodeProgressBar, PeriodicEval, budget_callbacks
from harness.training.build import build_model, check_device, check_replay_memory
from harness.training.callbacks import EpisodeLogger, EpochLogger, VecEpisodeStates


def heap_batches(config: Experiment) -> bool:
    """Whether ``config``'s trunk asks glibc to keep freed heap blocks (its ``heap_batches``).

    The paper CNN's batches are hundreds of MB: reused heap blocks serve them faster than fresh,
    page-faulting mmaps. Small trunks run slower so: pixel-ppo's update took 1.24x as long, 1.72x
    with stride-2 maps (bench/bench_heap.py), so the setting belongs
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
        logger = EpisodeLogger(run_dir, get_method(config.method), env, config.env.id == PAPER_TASK)
        hooks = [*stops, *callbacks, logger]
        if isinstance(model, OnPolicyAlgorithm):
            hooks.append(EpochLogger(run_dir))
        episodes = config.budget.episodes
        if progress_bar and episodes:
            hooks.append(EpisodeProgressBar(episodes))
        model.learn(total, callback=CallbackList(hooks), progress_bar=progress_bar and not episodes)
        model.save(run_dir / "model.zip")
        if (stats := ObservationStats.of(model)) is not None:
            write_atomic(run_dir / FILENAME, stats.to_json())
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
