"""What the benches share: timing in a fresh process, sides alternated over rounds, medians and ratios,
microseconds a call, and an earlier commit of this repository checked out into a git worktree."""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TypeVar

K = TypeVar("K", bound=Hashable)
T = TypeVar("T")

ROOT = Path(__file__).resolve().parent.parent
"""The repository root: the working tree the benches belong to."""

BEFORE_SPEED_WORK = "223dab9"  # the last commit before the lean training paths


def median_in_fresh_process(target: Callable[..., None], *args: object) -> float:
    """The median of the times that ``target`` measures in a freshly spawned process.

    For what is set process-wide (the allocator, ``HARNESS_SPEED_OFF``, torch's threads): the child runs
    ``target(*args, queue)``, which puts one list of seconds on ``queue``.

    :param target: a picklable function (module level) that puts a list of floats on its last argument.
    :param args: its other arguments, picklable.
    :returns: the median of that list.
    """
    context = mp.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=target, args=(*args, queue))
    process.start()
    times: list[float] = queue.get()
    process.join()
    return statistics.median(times)


def alternate(
    sides: Mapping[K, Callable[[], T]],
    rounds: int,
    *,
    each: Callable[[int, K, T], None] | None = None,
) -> dict[K, list[T]]:
    """Measure every side once a round, in ``sides``' order in even rounds and reversed in odd ones.

    The ABBA order: a drift of the machine's speed that is linear in time weighs on every side alike.

    :param sides: each side's name and a call that measures it once (seconds, a rate, or a record).
    :param rounds: how many times each side is measured.
    :param each: called after every measurement with the round (from 0), the side and its value,
        e.g. to print it as it comes.
    :returns: each side's measurements, in round order, its keys in ``sides``' order.
    """
    measured: dict[K, list[T]] = {side: [] for side in sides}
    order = list(sides)
    for round_ in range(rounds):
        for side in order if round_ % 2 == 0 else order[::-1]:
            value = sides[side]()
            measured[side].append(value)
            if each is not None:
                each(round_, side, value)
    return measured


def medians(times: Mapping[K, Sequence[float]]) -> dict[K, float]:
    """Each side's median.

    :param times: each side's measurements (none empty).
    :returns: the median of each, under the same keys in the same order.
    """
    return {side: statistics.median(values) for side, values in times.items()}


def ratios(medians: Mapping[K, float], base: K) -> dict[K, float]:
    """Each side's value over ``base``'s (``base`` itself gives 1).

    :param medians: one figure a side, e.g. from :func:`medians`.
    :param base: the side the others are divided by.
    :returns: ``medians[side] / medians[base]`` for every side, in the same order.
    """
    return {side: value / medians[base] for side, value in medians.items()}


def per_call(function: Callable[[], object], calls: int) -> float:
    """Microseconds a call of ``function``, over ``calls`` calls after a warm-up of a tenth as many
    (at least 10).

    :param function: the call timed, with no arguments.
    :param calls: how many calls are timed.
    :returns: the mean microseconds a call.
    """
    for _ in range(max(calls // 10, 10)):
        function()
    start = time.perf_counter()
    for _ in range(calls):
        function()
    return (time.perf_counter() - start) / calls * 1e6


@contextlib.contextmanager
def checkout(ref: str) -> Iterator[Path]:
    """The tree of ``ref`` in a temporary folder (its own git worktree of :data:`ROOT`), removed
    afterwards.

    :param ref: a commit, branch or tag of this repository.
    :returns: a context manager that gives the tree's folder.
    """
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(tree), ref], cwd=ROOT, check=True)
        try:
            yield tree
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=False)
