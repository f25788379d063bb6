"""pixel-ppo's update: KeypointCNN's textbook formula, its dense forward, and its live window.

Three ways to compute the same function (values and gradients equal to fp32 rounding,
tests/test_pixel_agent.py): ``textbook: true`` as the formula reads (the maps scaled, torch's
default layout); ``window: false``, the dense forward (the temperature folded into the second
convolution's weights, channels_last frames); and the default, which computes the maps only on the
window of cells that see a drawn pixel, every other cell as a constant frame's
(custom_policies/speed/keypoint_window.py). This bench times one PPO update of pixel-ppo (16 envs x 32
steps of real fast-renderer frames, its 10 epochs of batch 256, SB3's ``PPO.train``) on each side,
each in a fresh spawned process (bench_heap's), the sides alternating over ``--rounds`` rounds, and
gives each side's time over the first's.

Run: .venv/bin/python -m bench.bench_keypoints --threads 2
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics

from bench.bench_heap import update_s
from bench.common import alternate

SIDES = {
    "textbook": ["policy.extractor_kwargs.textbook=true"],
    "forward, dense": ["policy.extractor_kwargs.window=false"],
    "forward, window (pixel-ppo.yaml)": [],
}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="torch threads")
    parser.add_argument("--updates", type=int, default=5, help="timed updates per process")
    parser.add_argument("--rounds", type=int, default=3, help="rounds, the sides alternating")
    args = parser.parse_args()

    def show(round_: int, name: str, seconds: float) -> None:
        print(f"round {round_ + 1}, {name}: {seconds:.3f} s an update", flush=True)

    sides = {
        name: functools.partial(update_s, overrides, False, args.updates, args.threads)
        for name, overrides in SIDES.items()
    }
    times = alternate(sides, args.rounds, each=show)
    base = statistics.mean(times[next(iter(SIDES))])
    for name, seconds in times.items():
        mean = statistics.mean(seconds)
        print(f"{name}: {mean:.3f} s an update, {mean / base:.3f} of the first", flush=True)
    print(f"(means over {args.rounds} rounds, {args.threads} threads)")


if __name__ == "__main__":
    main()
