"""pixel-ppo's update: KeypointCNN's textbook formula, its forward (the same function), and the crop.

KeypointCNN's forward folds the temperature into the second convolution's weights and runs the
convolutions on channels_last frames; ``textbook: true`` computes the features as the formula
reads (the maps scaled, torch's default layout). Values and gradients agree to fp32 rounding
(tests/test_pixel_agent.py). ``crop_rows: [2, 21]`` reads only the rows that are ever drawn, a
different network: 9 x 37 maps instead of 14 x 37 (it learned less: docs/pixel-agent-2026-12-22b/).
This bench times one PPO update of pixel-ppo (16 envs x 32 steps of real fast-renderer frames, its
10 epochs of batch 256, SB3's ``PPO.train``) on each side, each in a fresh spawned process
(bench_heap's), the sides alternating over ``--rounds`` rounds, and gives each side's time over the
first's.

Run: .venv/bin/python bench/bench_keypoints.py --threads 2
"""

from __future__ import annotations

import argparse
import os
import statistics

from bench_heap import update_s

SIDES = {
    "textbook": ["policy.extractor_kwargs.textbook=true"],
    "forward (pixel-ppo.yaml)": [],
    "forward, rows 2-20": ["policy.extractor_kwargs.crop_rows=[2, 21]"],
}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="torch threads")
    parser.add_argument("--updates", type=int, default=5, help="timed updates per process")
    parser.add_argument("--rounds", type=int, default=3, help="rounds, the sides alternating")
    args = parser.parse_args()
    times: dict[str, list[float]] = {name: [] for name in SIDES}
    for round_ in range(args.rounds):
        order = list(SIDES) if round_ % 2 == 0 else list(SIDES)[::-1]
        for name in order:
            seconds = update_s(SIDES[name], False, args.updates, args.threads)
            times[name].append(seconds)
            print(f"round {round_ + 1}, {name}: {seconds:.3f} s an update", flush=True)
    base = statistics.mean(times[next(iter(SIDES))])
    for name, seconds in times.items():
        mean = statistics.mean(seconds)
        print(f"{name}: {mean:.3f} s an update, {mean / base:.3f} of the first", flush=True)
    print(f"(means over {args.rounds} rounds, {args.threads} threads)")


if __name__ == "__main__":
    main()
