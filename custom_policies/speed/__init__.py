"""The speed machinery: every hand-written numeric piece the algorithms run, in one audited place.

Each technique computes what the library computes (the same bits, tested, unless its row says
otherwise) in less time, and each has an off switch: ``HARNESS_SPEED_OFF`` is a comma-separated list
of the names below (``all`` for every one), read where the technique decides to run, so a run
with ``HARNESS_SPEED_OFF=written,flat`` takes autograd's gradients and torch's own optimizers.
``bench/bench_library.py`` measures each technique against the best library option on the job it
serves (one run, fresh processes, alternating sides); docs/speed.md gives its figures.

Measured with ``python -m bench.bench_library`` (its five default jobs, 3 rounds; the flushing row
``--jobs dqn-zoo-full qrdqn-zoo-full --rounds 5``), ``python -m bench.bench_pixels --only cnn --steps 5
--threads 2`` and ``python -m bench.bench_keypoints --threads 2``, each in one run, on a 2-core AMD
EPYC (AVX2, no AVX-512) on 2026-12-24; outputs in docs/results/speed-library/. A gain is the library
option's time over the technique's on the job (1.26: the library takes 26% longer). The jobs: the
training of ddqn-initial, dqn-zoo, qrdqn-zoo, ppo and ppo-zoo (in that order below), the paper CNN's
gradient step (cnn-dqn) and pixel-ppo's update.

flat optimizers (``adam``, ``rmsprop``, ``flat``, ``optimizers``)
    replace torch's Adam and RMSprop at their fastest (``fused=True``, ``foreach=True``);
    gain 1.26, 1.11, 1.11, 1.21, 1.51; the paper CNN's step 2.50.
    Off: ``HARNESS_SPEED_OFF=flat``. Kept.
written-out gradients (``dense``, ``dqn/dense_step.py``, ``qrdqn/``, ``ppo/``)
    replace autograd (torch.compile of the step is slower still here: 2.08 and 1.88 of the default
    on ddqn-initial and dqn-zoo); gain 1.27, 1.17, 1.29, 1.12, 1.26; the paper CNN's dense head 2.65.
    Off: ``HARNESS_SPEED_OFF=written``. Kept.
lean forwards (``lean``, ``greedy``, ``dqn/buffers.py``)
    replace SB3's module calls: the module-free forwards, the short greedy predict and test path,
    the skipped mode switches, the unchecked categorical, LeanReplayBuffer; gain 1.33, 1.21, 1.38,
    1.57, 1.51. Off: ``HARNESS_SPEED_OFF=lean``. Kept.
background trunk (``background``)
    replaces the paper CNN's dense convolutions; gain 3.64 on its step.
    Off: ``policy.extractor_kwargs.background: null``. Kept.
keypoint window (``keypoint_window``)
    replaces KeypointCNN's dense forward; gain 2.89 on pixel-ppo's update.
    Off: ``policy.extractor_kwargs.window: false``. Kept.
kept heap (``memory``)
    replaces glibc's default allocator for the paper CNN; gain 1.35 on its step.
    Off: ``HARNESS_SPEED_OFF=heap``. Kept.
denormal flushing (``lean.FlushesDenormals``, ``flushing``)
    replaces torch's default arithmetic while a DQN learns; gain 1.00 and 1.01 on the whole dqn-zoo
    and qrdqn-zoo runs (50,000 steps, 5 rounds), 0.97-1.00 on the short jobs: under 10% on this CPU
    (an earlier CPU gave 1.13-1.22 on those rows: docs/speed.md). Off:
    ``algo.flush_denormal: false``. Kept for now: its removal retires a YAML key that every DQN run
    folder's config.yaml carries.
compiled (``compiled``) and precision (``precision``)
    are the library options themselves: torch.compile with an eager fallback (``algo.compile``,
    ChunkedRMSprop's ``fuse_large``), torch's autocast dtype per device (``algo.precision``).

Removed: the native RMSprop kernel, a C loop over torch's RMSprop update, gained 1.07 on
ddqn-initial (its job), under the 10% a hand-written piece must earn; every figure above was
measured with it in place. The runs learn the same episodes without it: it was checked bit for bit
against torch's kernels.
"""

from __future__ import annotations

import os

SWITCH = "HARNESS_SPEED_OFF"
NAMES = ("flat", "written", "lean", "heap")


def enabled(name: str) -> bool:
    """Whether technique ``name`` (one of :data:`NAMES`) runs: not named in ``$HARNESS_SPEED_OFF``."""
    off = {word.strip() for word in os.environ.get(SWITCH, "").split(",")}
    return name not in off and "all" not in off
