"""``python -m harness.tune METHOD``: an Optuna study of METHOD's search space (studies/METHOD.yaml).

TPE sampler (seeded), median pruner on the periodic evaluations, resumable: re-running the same
command continues the study until it holds --trials finished (complete or pruned) trials. Default
storage is an Optuna journal file under runs/studies/NAME/ (safe for --jobs N on one machine);
--storage postgresql://... shares one study among workers on many machines, with heartbeats so a
killed worker's trial is failed and retried. Outputs in runs/studies/NAME/: trials.csv,
history.png, importance.png, best.yaml (an experiment harness.train accepts) and TensorBoard hparams.
"""

from __future__ import annotations

import sys

from harness.core.cli import ArgumentParser, exit_status, run_cli, stop_on_sigterm
from harness.core.tasks import TASKS
from harness.tuning.study import STUDIES_DIR
from harness.tuning.tune import PRUNERS, TuneSettings, run_study


def parser() -> ArgumentParser:
    parser = ArgumentParser(prog="python -m harness.tune", description=__doc__)
    studies = ", ".join(sorted(path.stem for path in STUDIES_DIR.glob("*.yaml")))
    parser.add_argument("method", help=f"a study in studies/ ({studies}) or a YAML path")
    parser.add_argument(
        "--trials", type=int, default=20, help="finished trials the study should hold (default 20)"
    )
    parser.add_argument("--timeout", type=float, help="stop starting trials after this many seconds")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes on this machine (default 1)")
    parser.add_argument(
        "--storage", help="Optuna storage URL (default: a journal file under runs/studies/NAME)"
    )
    parser.add_argument("--study-name", help="study name (default: METHOD)")
    parser.add_argument(
        "--seeds-per-trial", type=int, help="training seeds per trial (default: the study file's trial.seeds)"
    )
    parser.add_argument(
        "--validate",
        type=int,
        nargs="?",
        const=5,
        default=5,
        metavar="N",
        help="after the study, retrain the top N complete trials on 5 fresh seeds, test each, and write "
        "best.yaml from the one with the best worst seed (on by default, N 5)",
    )
    parser.add_argument(
        "--no-validate",
        dest="validate",
        action="store_const",
        const=0,
        help="skip the validation stage: best.yaml from the best trial value",
    )
    parser.add_argument(
        "--enqueue",
        action="append",
        default=[],
        metavar="EXPERIMENT",
        help="try this experiment's params first: a tuned row's or a best.yaml's provenance.params, else "
        "the row's own values, e.g. the zoo row (repeatable; skipped when the study already holds them)",
    )
    parser.add_argument(
        "--sampler-seed",
        type=int,
        help="TPE seed, worker i using seed + i (default: drawn from the study name)",
    )
    parser.add_argument(
        "--heartbeat", type=int, default=10, help="RDB heartbeat interval, seconds (default 10)"
    )
    parser.add_argument("--grace", type=int, default=30, help="RDB grace period before a silent trial fails")
    parser.add_argument(
        "--pruner",
        choices=tuple(PRUNERS),
        default="median",
        help="; ".join(f"{name}: {what}" for name, what in PRUNERS.items()),
    )
    parser.add_argument(
        "--task",
        default="cartpole",
        choices=tuple(TASKS),
        help="tune on this task: cartpole (default) reads studies/METHOD.yaml, acrobot or lunarlander "
        "studies/TASK/METHOD.yaml (study name METHOD-TASK)",
    )
    parser.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress bar")
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the --jobs workers as tasks on this Ray cluster (several nodes need a shared --storage)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = vars(parser().parse_args(argv))
    settings = TuneSettings(**{**args, "enqueue": tuple(args["enqueue"])})
    stop_on_sigterm()
    try:
        outcome = run_study(settings)
    except KeyboardInterrupt as stop:
        print(
            "interrupted: finished trials are kept in the study's storage and the ones in progress "
            "are marked failed; re-run the same command to go on",
            file=sys.stderr,
        )
        return exit_status(stop)
    counts = outcome.counts
    print(
        f"{outcome.finished} finished ({counts['complete']} complete, {counts['pruned']} pruned, "
        f"{counts['fail']} failed) in {outcome.wall_s:.0f} s"
    )
    if outcome.cost_s:
        costs = ", ".join(f"{state} {seconds:.1f} s" for state, seconds in outcome.cost_s.items())
        print(f"trial cost, median: {costs}")
    if outcome.validated:
        chosen = outcome.validated
        print(f"validated: trial {chosen['trial']}, on each validation seed (100 test episodes):")
        print(f"  {'seed':>7}  {'test mean':>9}  {'training wall s':>15}")
        walls = chosen["walls"] or [float("nan")] * len(chosen["scores"])
        for seed, score, wall in zip(chosen["seeds"], chosen["scores"], walls, strict=False):
            print(f"  {seed:>7}  {score:>9.1f}  {wall:>15.1f}")
        print(
            f"worst {chosen['worst']:.1f}, {chosen['solved']}/{len(chosen['scores'])} solved -> "
            f"{settings.study_dir / 'best.yaml'}; all candidates in {settings.study_dir / 'validation.md'}"
        )
    elif outcome.best:
        best = outcome.best
        print(f"best: trial {best['trial']} value {best['value']:.2f} -> {settings.study_dir / 'best.yaml'}")
    for failure in outcome.failures:
        print(f"worker failed: {failure}", file=sys.stderr)
    print(f"wall {outcome.wall_s:.0f} s", flush=True)
    return 1 if outcome.failures else 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.tune", main))
