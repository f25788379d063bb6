"""This tree's training wall time against an earlier commit's, and whether both learn the same episodes.

For each experiment and seed, trains the run once with this working tree and once with ``--baseline``
(a commit checked out into a temporary git worktree), each in a fresh process with one torch
thread, alternating which goes first; prints each pair's training wall time (the harness's own
"trained in" figure: no process start, no test) and whether the two runs' episodes.csv are the
same (bench.same_episodes's comparison: every column exact, q_value to 1e-6). Then the median
ratio (this tree / baseline) per experiment.
Default baseline: 223dab9, the last commit before the lean training paths.
Goal for ppo: ratio <= 0.6.
Run: make bench   (or .venv/bin/python -m bench.bench_speedup --only ppo --seeds 3)
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from bench.common import BEFORE_SPEED_WORK, ROOT, checkout, medians
from bench.same_episodes import compare

EXPERIMENTS = ("ppo", "dqn-initial", "ddqn-initial", "dqn-v2")
TRAINED = re.compile(r"trained in ([0-9.]+) s")


def train_wall(tree: Path, experiment: str, seed: int, run_dir: Path, extra: list[str]) -> float:
    """Train one run with the code in ``tree``; its training wall seconds."""
    command = [sys.executable, "-m", "harness.train", experiment, "--seed", str(seed)]
    command += ["--run-dir", str(run_dir), "--no-test", "--no-progress", "--threads", "1", *extra]
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True, check=False)
    match = TRAINED.search(done.stdout)
    if done.returncode != 0 or match is None:
        raise SystemExit(f"{experiment} seed {seed} failed in {tree}:\n{done.stderr[-2000:]}")
    return float(match.group(1))


def main() -> int:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument(
        "--baseline",
        default=BEFORE_SPEED_WORK,
        help=f"the commit to compare with (default {BEFORE_SPEED_WORK})",
    )
    parser.add_argument(
        "--only", nargs="+", default=list(EXPERIMENTS), help="experiments (default: all four)"
    )
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 of each (default 3)")
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], help="--set for this tree's runs only"
    )
    args = parser.parse_args()
    extra = [item for override in args.overrides for item in ("--set", override)]
    with tempfile.TemporaryDirectory() as tmp, checkout(args.baseline) as baseline:
        ratios: dict[str, list[float]] = {name: [] for name in args.only}
        same = 0
        for name in args.only:
            for seed in range(args.seeds):
                sides = [("this tree", ROOT, extra), ("baseline", baseline, [])]
                walls = {}
                for label, tree, flags in sides if seed % 2 == 0 else sides[::-1]:
                    walls[label] = train_wall(tree, name, seed, Path(tmp) / label / name / str(seed), flags)
                lines = compare(
                    *(Path(tmp) / label / name / str(seed) for label in ("this tree", "baseline"))
                )
                identical = not any(line.startswith("DIFF") for line in lines)
                same += identical
                ratio = walls["this tree"] / walls["baseline"]
                ratios[name].append(ratio)
                print(
                    f"{name:<13} seed {seed}: this tree {walls['this tree']:6.1f} s, baseline "
                    f"{walls['baseline']:6.1f} s, ratio {ratio:.3f}; episodes "
                    f"{'identical' if identical else 'differ: ' + '; '.join(lines)}",
                    flush=True,
                )
    print(f"median training wall time ratio, this tree / {args.baseline} (one torch thread):")
    for name, median in medians(ratios).items():
        print(f"  {name:<13} {median:.3f}  ({len(ratios[name])} seeds)")
    total = sum(len(values) for values in ratios.values())
    print(f"identical episodes in {same} of {total} pairs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
