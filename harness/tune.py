"""``python -m harness.tune METHOD``: an Optuna study of METHOD's search space (studies/METHOD.yaml).

TPE sampler (seeded), median pruner on the periodic evaluations, resumable: re-running the same
command continues the study until it holds --trials finished (complete or pruned) trials. Default
storage is an Optuna journal file under runs/studies/NAME/ (safe for --jobs N on one machine);
--storage postgresql://... shares one study among workers on many machines, with heartbeats so a
killed worker's trial is failed and retried. Outputs in runs/studies/NAME/: trials.csv,
history.png, importance.png, best.yaml (an experiment harness.train accepts) and TensorBoard hparams.
"""

from __future__ import annotations

import datetime
import multiprocessing as mp
import os
import socket
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.storages import JournalStorage, RDBStorage, RetryHeartbeatStaleTrialCallback
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState
from tqdm.auto import tqdm

from harness.config import dump_config
from harness.errors import ArgumentParser, HarnessError, run_cli
from harness.rundir import RUNS_DIR, write_atomic
from harness.study import StudyDef, build_config, load_study, overrides_for, run_trial

FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
warnings.filterwarnings("ignore", category=ExperimentalWarning)  # optuna's matplotlib plots


def _rdb_storage(url: str, heartbeat: int, grace: int) -> RDBStorage:
    """RDBStorage with heartbeats; retried when another worker is creating the same tables right now."""
    for attempt in range(6):
        try:
            return RDBStorage(
                url,
                heartbeat_interval=heartbeat,
                grace_period=grace,
                heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(max_retry=3),
                engine_kwargs={"pool_pre_ping": True},
            )
        except Exception as error:
            racing = "duplicate key" in str(error) or "already exists" in str(error)
            if not racing or attempt == 5:
                raise
            time.sleep(0.5 * (attempt + 1))
    raise AssertionError("unreachable")


def open_storage(url: str | None, study_dir: Path, heartbeat: int, grace: int) -> optuna.storages.BaseStorage:
    """The journal file under ``study_dir`` by default, else an RDB URL with heartbeats."""
    try:
        if url is None or url.endswith(".log"):
            study_dir.mkdir(parents=True, exist_ok=True)
            return JournalStorage(JournalFileBackend(url or str(study_dir / "journal.log")))
        return _rdb_storage(url, heartbeat, grace)
    except Exception as error:  # sqlalchemy and driver errors: a bad or unreachable URL
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise HarnessError(f"cannot open storage {url}: {reason}") from None


def finished_count(study: optuna.Study) -> int:
    return len(study.get_trials(deepcopy=False, states=FINISHED))


def _objective(study_def: StudyDef, trials_dir: Path, seeds: list[int]) -> Any:
    def objective(trial: optuna.Trial) -> float:
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
        try:
            return run_trial(study_def, trial, trials_dir, seeds)
        except (ValueError, RuntimeError, FloatingPointError) as error:  # e.g. NaN logits in a distribution
            trial.set_user_attr("reason", f"{type(error).__name__}: {error}"[:500])
            raise

    return objective


def worker(args: dict[str, Any], index: int) -> None:
    """One optimisation loop against the shared storage (a process of its own when --jobs > 1)."""
    import torch

    torch.set_num_threads(args["threads"])
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study_def = load_study(args["method"])
    storage = open_storage(args["storage"], args["study_dir"], args["heartbeat"], args["grace"])
    pruner = (
        optuna.pruners.MedianPruner(**{"n_startup_trials": 5, "n_warmup_steps": 2, **study_def.pruner})
        if args["pruner"] == "median"
        else optuna.pruners.NopPruner()
    )
    study = optuna.create_study(
        study_name=args["study_name"],
        storage=storage,
        direction="maximize",
        load_if_exists=True,
        sampler=optuna.samplers.TPESampler(seed=args["seed"] + index),
        pruner=pruner,
    )
    remaining = args["trials"] - finished_count(study)
    if remaining <= 0:
        return
    study.optimize(
        _objective(study_def, args["study_dir"] / "trials", args["seeds"]),
        n_trials=remaining if args["jobs"] == 1 else None,
        timeout=args["timeout"],
        callbacks=[optuna.study.MaxTrialsCallback(args["trials"], states=FINISHED)],
        catch=(ValueError, RuntimeError, FloatingPointError),
        show_progress_bar=args["jobs"] == 1 and args["progress"],
    )


def _watch(processes: list[Any], study: optuna.Study, trials: int, progress: bool) -> None:
    """A progress bar over the shared study while worker processes run."""
    bar = tqdm(total=trials, initial=finished_count(study), unit="trial", disable=not progress)
    while any(p.is_alive() for p in processes):
        time.sleep(2.0)
        bar.n = min(trials, finished_count(study))
        complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if complete:
            bar.set_postfix_str(f"best {max(t.value for t in complete):.1f}")
        bar.refresh()
    bar.close()


def write_outputs(study: optuna.Study, study_def: StudyDef, study_dir: Path) -> dict[str, Any] | None:
    """trials.csv, history.png, importance.png, TensorBoard hparams and best.yaml."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from torch.utils.tensorboard import SummaryWriter

    write_atomic(study_dir / "trials.csv", study.trials_dataframe().to_csv(index=False))
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    with SummaryWriter(str(study_dir / "tensorboard")) as writer:
        for trial in study.get_trials(deepcopy=False, states=FINISHED):
            value = (
                trial.value if trial.value is not None else max(trial.intermediate_values.values(), default=0)
            )
            hparams = {
                k: v if isinstance(v, (int, float, str, bool)) else str(v) for k, v in trial.params.items()
            }
            writer.add_hparams(hparams, {"hparam/objective": value}, run_name=f"trial-{trial.number}")
    if not complete:
        return None
    optuna.visualization.matplotlib.plot_optimization_history(study)
    plt.savefig(study_dir / "history.png", dpi=110, bbox_inches="tight")
    plt.close("all")
    if len(complete) >= 2 and len({str(t.params) for t in complete}) >= 2:
        optuna.visualization.matplotlib.plot_param_importances(study)
        plt.savefig(study_dir / "importance.png", dpi=110, bbox_inches="tight")
        plt.close("all")
    best = study.best_trial
    config = build_config(study_def, best.params)
    config["description"] = f"{study_def.method} tuned: study {study.study_name}, trial {best.number}"
    config["paper_score"] = None
    config["provenance"] = {
        "study": study.study_name,
        "trial": best.number,
        "value": round(float(best.value), 3),
        "date": datetime.date.today().isoformat(),
        "study_file": Path(study_def.source).name,
        "params": {k: v for k, v in overrides_for(study_def, best.params).items()},
    }
    write_atomic(study_dir / "best.yaml", dump_config(config))
    return {"trial": best.number, "value": best.value}


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.tune", description=__doc__)
    parser.add_argument("method", help="a study in studies/ (dqn, ddqn, dueling-ddqn, ppo, qrdqn)")
    parser.add_argument(
        "--trials", type=int, default=20, help="finished trials the study should hold (default 20)"
    )
    parser.add_argument("--timeout", type=float, help="stop starting trials after this many seconds")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes on this machine (default 1)")
    parser.add_argument(
        "--storage", help="Optuna storage URL (default: a journal file under runs/studies/NAME)"
    )
    parser.add_argument("--study-name", help="study name (default: METHOD)")
    parser.add_argument("--seeds-per-trial", type=int, default=1, help="training seeds per trial (default 1)")
    parser.add_argument("--sampler-seed", type=int, default=0, help="TPE seed (worker i uses seed + i)")
    parser.add_argument(
        "--heartbeat", type=int, default=10, help="RDB heartbeat interval, seconds (default 10)"
    )
    parser.add_argument("--grace", type=int, default=30, help="RDB grace period before a silent trial fails")
    parser.add_argument(
        "--pruner",
        choices=("median", "none"),
        default="median",
        help="median: MedianPruner on the periodic evaluations (default); none: no pruning",
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    args = parser.parse_args(argv)
    if args.trials < 1 or args.jobs < 1 or args.seeds_per_trial < 1:
        raise HarnessError("--trials, --jobs and --seeds-per-trial must be at least 1")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study_def = load_study(args.method)
    name = args.study_name or Path(args.method).stem
    study_dir = RUNS_DIR / "studies" / name
    settings = {
        "method": args.method,
        "storage": args.storage,
        "study_dir": study_dir,
        "study_name": name,
        "trials": args.trials,
        "timeout": args.timeout,
        "jobs": args.jobs,
        "seed": args.sampler_seed,
        "seeds": list(range(args.seeds_per_trial)),
        "heartbeat": args.heartbeat,
        "grace": args.grace,
        "threads": max(1, (os.cpu_count() or 1) // args.jobs),
        "progress": not args.no_progress,
        "pruner": args.pruner,
    }
    storage = open_storage(args.storage, study_dir, args.heartbeat, args.grace)
    study = optuna.create_study(study_name=name, storage=storage, direction="maximize", load_if_exists=True)
    print(
        f"study {name}: {finished_count(study)} of {args.trials} trials finished; storage "
        f"{args.storage or study_dir / 'journal.log'}",
        flush=True,
    )
    start = time.perf_counter()
    if args.jobs == 1:
        worker(settings, 0)
    else:
        context = mp.get_context("spawn")
        processes = [context.Process(target=worker, args=(settings, i)) for i in range(args.jobs)]
        for process in processes:
            process.start()
        _watch(processes, study, args.trials, settings["progress"])
        for process in processes:
            process.join()
    trials = study.get_trials(deepcopy=False)
    count = {state.name.lower(): sum(t.state == state for t in trials) for state in TrialState}
    best = write_outputs(study, study_def, study_dir)
    print(
        f"{finished_count(study)} finished ({count['complete']} complete, {count['pruned']} pruned, "
        f"{count['fail']} failed) in {time.perf_counter() - start:.0f} s"
    )
    if best:
        print(f"best: trial {best['trial']} value {best['value']:.2f} -> {study_dir / 'best.yaml'}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.tune", main))
