"""eval/mean_score (greedy evaluations, 10 episodes) of a run folder's TensorBoard file, as CSV.

Usage: python evals_from_tensorboard.py RUN_DIR > NAME-evaluations.csv (the runs below were stopped
before their evaluations.csv was written).
"""

import glob
import sys

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

events = EventAccumulator(sorted(glob.glob(sys.argv[1] + "/events*"))[-1])
events.Reload()
print("timesteps,mean")
for event in events.Scalars("eval/mean_score"):
    print(f"{event.step},{event.value:.2f}")
