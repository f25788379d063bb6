"""The seeds bar, interleaved: this commit's ``--seeds 10`` against a baseline's ``--seeds 5``.

The bar: ``python -m harness.reproduce --seeds 10 --pixel-seeds 0`` (the state-based matrix) at this
commit finishes in at most the wall time that ``--seeds 5`` took at ``--baseline`` (default 223dab9,
the last commit before the lean training paths). Two whole commands an hour apart cannot settle that
on a shared VM whose speed drifts, so each side's matrix is split into the same two halves of rows
and the four commands run in the order baseline half 1, this commit half 1, this commit half 2,
baseline half 2 (ABBA): a linear drift then weighs both sides alike. Each half is a real reproduce
command with two workers (``--jobs 2``), in its own git worktree of the side's commit (so that the
working tree can be edited meanwhile), into fresh folders under ``--out``. Each side's wall time is
the sum of its two halves' command wall times (process start and report included); a half's workers
idle at its end once, so each side pays two such tails where one whole command pays one.

Prints each command's wall time, both sums and their ratio, and whether every run both sides have
(seeds 0-4) learned the same episodes (bench.same_episodes); writes ``walls.csv`` and each
command's log to ``--out``.
Run: .venv/bin/python -m bench.bench_seeds --out /tmp/seeds-bar   (about 90 min on 2 cores); with
``--same-rows`` the head runs only the baseline's rows, so that both sides do the same work a seed.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import os
import subprocess
import sys
import time
from pathlib import Path

import yaml

from bench.common import BEFORE_SPEED_WORK, checkout
from bench.same_episodes import compare
from harness.execution.reproduce import MATRIX_GROUPS

# Half 1: about half of the baseline's five-seed training time (by a measured run's per-row walls);
# the rest of each side's matrix is half 2, so a row added since lands there.
HALF_1 = ("dqn-v2", "ddqn-tuned", "qrdqn-zoo", "qrdqn-tuned", "dqn-initial", "ddqn-initial", "ddqn-v2")


def state_matrix(tree: Path) -> list[str]:
    """The state-based experiments that ``make reproduce`` runs in ``tree``, read from its YAMLs."""
    names = []
    for path in sorted((tree / "harness" / "experiments").glob("*.yaml")):
        config = yaml.safe_load(path.read_text())
        if config.get("group") in MATRIX_GROUPS and config.get("env", {}).get("observation") != "pixels":
            names.append(path.stem)
    return names


def run_half(tree: Path, names: list[str], seeds: int, out: Path, side: str, half: int) -> float:
    """Half ``half`` (1 or 2) of ``side``'s matrix, ``names``, as one reproduce command in ``tree``:
    its wall seconds. Runs go to ``out/SIDE/runs``, the report and log to ``out/SIDE-half-N``."""
    label = f"{side}-half-{half}"
    command = [sys.executable, "-m", "harness.reproduce", "--seeds", str(seeds), "--pixel-seeds", "0"]
    command += ["--jobs", "2", "--no-progress", "--runs-dir", str(out / side / "runs")]
    command += ["--results-dir", str(out / label / "results"), "--only", *names]
    env = {**os.environ, "PYTHONPATH": str(tree), "SDL_VIDEODRIVER": "dummy"}
    log = out / f"{label}.log"
    start = time.perf_counter()
    with log.open("w") as handle:
        done = subprocess.run(
            command, cwd=tree, env=env, stdout=handle, stderr=subprocess.STDOUT, check=False
        )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{label} failed (exit {done.returncode}); see {log}")
    name = f"{side} half-{half}"
    print(f"{name:<24} {len(names):2d} rows x {seeds:2d} seeds: {wall / 60:6.2f} min", flush=True)
    return wall


def main() -> int:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--baseline", default=BEFORE_SPEED_WORK, help=f"(default {BEFORE_SPEED_WORK})")
    parser.add_argument("--head", default="HEAD", help="the commit measured against it (default HEAD)")
    parser.add_argument("--out", type=Path, required=True, help="a new folder for the runs and logs")
    parser.add_argument(
        "--same-rows",
        action="store_true",
        help="the head runs only the rows the baseline's matrix has (rows added since are left out)",
    )
    args = parser.parse_args()
    if args.out.exists():
        print(f"bench_seeds: --out {args.out} exists; give a new folder", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True)
    with contextlib.ExitStack() as stack:
        trees = {"baseline": stack.enter_context(checkout(args.baseline))}
        trees["head"] = stack.enter_context(checkout(args.head))
        seeds = {"baseline": 5, "head": 10}
        matrices = {side: state_matrix(tree) for side, tree in trees.items()}
        if args.same_rows:
            added = [name for name in matrices["head"] if name not in matrices["baseline"]]
            matrices["head"] = [name for name in matrices["head"] if name in matrices["baseline"]]
            print(f"--same-rows: the head leaves out {' '.join(added) or 'nothing'}", flush=True)
        halves = {}
        for side, names in matrices.items():
            first = [name for name in HALF_1 if name in names]
            halves[side] = (first, [name for name in names if name not in first])
        walls: dict[str, list[float]] = {"baseline": [], "head": []}
        for side, half in (("baseline", 0), ("head", 0), ("head", 1), ("baseline", 1)):
            walls[side].append(
                run_half(trees[side], halves[side][half], seeds[side], args.out, side, half + 1)
            )
    with (args.out / "walls.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["side", "commit", "seeds", "half", "rows", "wall_s"])
        for side, commit in (("baseline", args.baseline), ("head", args.head)):
            for half, wall in enumerate(walls[side]):
                writer.writerow(
                    [side, commit, seeds[side], half + 1, " ".join(halves[side][half]), f"{wall:.1f}"]
                )
    total = {side: sum(values) for side, values in walls.items()}
    print(f"baseline {args.baseline} --seeds 5: {total['baseline'] / 60:.2f} min")
    print(f"head {args.head} --seeds 10: {total['head'] / 60:.2f} min")
    print(f"ratio, ten seeds / five: {total['head'] / total['baseline']:.3f} (the bar: <= 1)")
    pairs = sorted((args.out / "baseline" / "runs").glob("*/seed-*"))
    differ = []
    for run in pairs:
        other = args.out / "head" / "runs" / run.parent.name / run.name
        if any(line.startswith("DIFF") for line in compare(run, other)):
            differ.append(f"{run.parent.name}/{run.name}")
    print(f"the same episodes in {len(pairs) - len(differ)} of {len(pairs)} runs both sides have", end="")
    print(f"; differ: {', '.join(differ)}" if differ else "")
    return 0


if __name__ == "__main__":
    sys.exit(main())
