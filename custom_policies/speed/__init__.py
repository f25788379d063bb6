"""The speed machinery: every hand-written numeric piece the algorithms run, in one audited place.

Each technique computes what the library computes (the same bits, tested, unless its row says
otherwise) in less time, and each has an off switch: ``HARNESS_SPEED_OFF`` is a comma-separated list
of the names below (``all`` for every one), read where the technique decides to run, so a run
with ``HARNESS_SPEED_OFF=written,flat`` takes autograd's gradients and torch's own optimizers.
``bench/bench_library.py`` measures each technique against the best library option on the job it
serves (one run, fresh processes, alternating sides); docs/speed.md gives its figures.

TECHNIQUES
"""

from __future__ import annotations

import os

SWITCH = "HARNESS_SPEED_OFF"
NAMES = ("native", "flat", "written", "lean", "heap")


def enabled(name: str) -> bool:
    """Whether technique ``name`` (one of :data:`NAMES`) runs: not named in ``$HARNESS_SPEED_OFF``."""
    off = {word.strip() for word in os.environ.get(SWITCH, "").split(",")}
    return name not in off and "all" not in off
