"""Do two run folders hold the same training episodes? ``python -m bench.same_episodes RUN_A RUN_B``.

Compares episodes.csv column by column (score, reward, loss, accuracy, epsilon exactly; q_value to a
relative 1e-6, since it is a batched forward pass) and test.json's scores; prints one line per
column and exits 1 on any difference. Used for the determinism check across refactors.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

EXACT = ("episode", "timesteps", "score", "reward", "loss", "accuracy", "epsilon")


def compare(a: Path, b: Path) -> list[str]:
    """One line per compared item; lines starting with DIFF are differences."""
    first, second = (pd.read_csv(run / "episodes.csv") for run in (a, b))
    lines = [f"episodes: {len(first)} vs {len(second)}"]
    if len(first) != len(second):
        return [*lines, "DIFF episode count"]
    for column in (*EXACT, "q_value"):
        x, y = first[column].to_numpy(float), second[column].to_numpy(float)
        if column == "q_value":
            same = np.allclose(x, y, rtol=1e-6, atol=0, equal_nan=True)
        else:
            same = np.array_equal(x, y, equal_nan=True)
        lines.append(f"{'same' if same else 'DIFF'} {column}")
    tests = [
        json.loads((run / "test.json").read_text())["scores"]
        for run in (a, b)
        if (run / "test.json").is_file()
    ]
    if len(tests) == 2:
        lines.append(
            f"{'same' if tests[0] == tests[1] else 'DIFF'} test scores (mean {np.mean(tests[0]):.2f})"
        )
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("run_a", type=Path)
    parser.add_argument("run_b", type=Path)
    args = parser.parse_args()
    lines = compare(args.run_a, args.run_b)
    print("\n".join(lines))
    return int(any(line.startswith("DIFF") for line in lines))


if __name__ == "__main__":
    sys.exit(main())
