"""Do the rows learn the same episodes at a baseline commit and in this tree? One seed, short budgets.

Each row trains at seed 0 twice, each time in a fresh process with one torch thread: in a git
worktree of ``--baseline`` and in this tree, with the same ``--set`` budget where the row's own is
long. Then bench.same_episodes compares the two run folders column by column (and the test
scores). Prints one block per row and exits 1 on any difference: the check a refactor or a removed
speed technique must pass.

Run: .venv/bin/python -m bench.same_rows --baseline 8e169f0 [--only ROW ...] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from bench.common import ROOT, checkout
from bench.same_episodes import compare

# row -> the --set overrides that shorten it (empty: its own budget)
ROWS: dict[str, tuple[str, ...]] = {
    "dqn-initial": (),
    "ddqn-initial": (),
    "dueling-initial": ("budget.episodes=60",),
    "ppo": ("budget.timesteps=20000",),
    "dqn-zoo": ("budget.timesteps=20000",),
    "qrdqn-zoo": ("budget.timesteps=20000",),
    "ppo-zoo": ("budget.timesteps=40000",),
    "trpo-zoo": ("budget.timesteps=30000",),
    "ddqn-tuned": (),
    "pixel-ppo": ("budget.timesteps=16384", "test.episodes=20"),
}


def train(tree: Path, row: str, run_dir: Path) -> None:
    """``python -m harness.train ROW`` at seed 0 in ``tree``, into ``run_dir``."""
    sets = [arg for override in ROWS[row] for arg in ("--set", override)]
    command = [sys.executable, "-m", "harness.train", row, "--seed", "0", "--run-dir", str(run_dir)]
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [*command, "--threads", "1", "--no-progress", *sets],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise SystemExit(f"{row} failed in {tree}:\n{done.stderr[-2000:]}")


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--baseline", required=True, help="the commit to compare with")
    parser.add_argument("--only", nargs="+", choices=tuple(ROWS), default=list(ROWS), help="these rows")
    parser.add_argument("--out", type=Path, help="keep the run folders here (default: a temporary folder)")
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="same-rows-"))
    differ = False
    with checkout(args.baseline) as baseline:
        for row in args.only:
            before, after = out / "before" / row, out / "after" / row
            train(baseline, row, before)
            train(ROOT, row, after)
            lines = compare(before, after)
            print(f"== {row} {' '.join(ROWS[row]) or '(its own budget)'}", *lines, sep="\n", flush=True)
            differ |= any(line.startswith("DIFF") for line in lines)
    print("the same episodes in every row" if not differ else "episodes differ: see DIFF lines above")
    return int(differ)


if __name__ == "__main__":
    sys.exit(main())
