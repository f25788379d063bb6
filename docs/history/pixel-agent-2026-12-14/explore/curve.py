"""Training episodes of an episodes.csv binned by env steps: count, mean score, wall seconds at the bin's end.

Usage: python curve.py EPISODES_CSV [BIN_STEPS]
"""

import sys

import pandas as pd

episodes = pd.read_csv(sys.argv[1])
step = int(sys.argv[2]) if len(sys.argv) > 2 else 10000
episodes["bin"] = episodes.timesteps // step
bins = episodes.groupby("bin").agg(n=("score", "size"), mean=("score", "mean"), wall=("wall_s", "max"))
print(bins.round(1))
