"""``python -m harness.evaluate RUN_DIR``: greedy test episodes on held-out seeds -> test.json (+ video)."""

from __future__ import annotations

import sys
from pathlib import Path

from harness.core.cli import ArgumentParser, run_cli
from harness.training.evaluate import describe, evaluate


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m harness.evaluate", description=__doc__)
    parser.add_argument("run_dir", type=Path, help="a run folder written by python -m harness.train")
    parser.add_argument(
        "--episodes", type=int, help="test episodes (default: the experiment's test.episodes)"
    )
    parser.add_argument("--video", action="store_true", help="also write videos/test-episode-0.mp4")
    parser.add_argument("--device", default="cpu", help="torch device (default cpu)")
    parser.add_argument(
        "--renderer",
        help="pixel runs: play the test on this renderer's frames (pygame or fast) instead of the "
        "run's own; writes test-RENDERER.json",
    )
    args = parser.parse_args(argv)
    result = evaluate(args.run_dir, args.episodes, args.video, args.device, args.renderer)
    print(f"{args.run_dir}: {describe(result)}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli("python -m harness.evaluate", main))
