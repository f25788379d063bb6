"""The median rule with running peers: a trial is judged against every trial that has reached its step.

Optuna's :class:`~optuna.pruners.MedianPruner` compares a trial's best intermediate value with the
median, at the same step, over *completed* trials only, and prunes nothing until ``n_startup_trials``
of them exist. With one worker that is every trial that came before. With two workers it is not: the
trial running beside this one has often passed the step already, yet it is not counted until it
finishes, so early trials run to the end unjudged and later ones are judged against fewer peers.
bench/bench_tune.py measured the cost: two workers did about 43% more training than one for the same
count of finished trials.

:class:`PeerMedianPruner` counts, beside the completed trials, the *running* trials that have
reported at this step (their value at the step, as for a completed trial). With one worker there are
no such trials, so it decides exactly as MedianPruner does; with several, each decision sees what one
worker would have seen had it run those trials first. Pruned and failed trials are left out, as in
MedianPruner.
"""

from __future__ import annotations

import numpy as np
import optuna
from optuna.pruners import MedianPruner
from optuna.study import StudyDirection
from optuna.trial import FrozenTrial, TrialState


class PeerMedianPruner(MedianPruner):
    """:class:`~optuna.pruners.MedianPruner` whose peers at a step are the completed trials and the
    running trials that reported at that step.

    :param n_startup_trials: no pruning until this many peers exist (completed trials, and running
        trials that reached the step being judged).
    :param n_warmup_steps: no pruning before this step.
    :param interval_steps: judge every this many steps after the warm-up.
    :param n_min_trials: at least this many peers must have a value at the step.
    """

    def peers(self, study: optuna.Study, trial: FrozenTrial, step: int) -> list[FrozenTrial]:
        """The trials ``trial`` is judged against at ``step``: completed ones, and running ones (not
        ``trial`` itself) that have reported at ``step``."""
        complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        running = [
            other
            for other in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
            if other.number != trial.number and step in other.intermediate_values
        ]
        return [*complete, *running]

    def prune(self, study: optuna.Study, trial: FrozenTrial) -> bool:
        step = trial.last_step
        if step is None or step < self._n_warmup_steps:
            return False
        # Judge at the first report of each interval after the warm-up (MedianPruner's rule).
        warmup, interval = self._n_warmup_steps, self._interval_steps
        floor = (step - warmup) // interval * interval + warmup
        earlier = [s for s in trial.intermediate_values if s != step]
        if earlier and max(earlier) >= floor:
            return False
        peers = self.peers(study, trial, step)
        if not peers or len(peers) < self._n_startup_trials:
            return False
        maximize = study.direction == StudyDirection.MAXIMIZE
        mine = np.asarray(list(trial.intermediate_values.values()), dtype=float)
        if np.isnan(mine).all():
            return True
        best = float(np.nanmax(mine) if maximize else np.nanmin(mine))
        at_step = np.asarray(
            [p.intermediate_values[step] for p in peers if step in p.intermediate_values], float
        )
        if len(at_step) < self._n_min_trials or np.isnan(at_step).all():
            return False
        median = float(np.nanpercentile(at_step, 50))  # not NaN: some value at the step is a number
        return best < median if maximize else best > median
