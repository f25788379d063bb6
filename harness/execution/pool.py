"""Worker processes shared by ``harness.reproduce`` and ``harness.tune``.

One rule for torch threads per worker, spawned workers that pull tasks from a queue, a watchdog that
ends a worker when its parent dies (a SIGKILL to the parent must not leave runs going on), and
Ctrl-C relayed to every worker as SIGINT so each can mark its run ``failed: interrupted``.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from harness.core.errors import HarnessError


def can_fork() -> bool:
    """Whether ``fork`` is a start method to use here: Linux only (macOS's system frameworks are not
    fork-safe, Windows has no fork). The caller must have run no parallel torch op: the workers each
    set their torch thread count, as DataLoader's forked workers do."""
    return sys.platform == "linux" and "fork" in mp.get_all_start_methods()


def threads_per_worker(workers: int) -> int:
    """torch threads for each of ``workers`` processes: the cores shared out, at least one."""
    return max(1, (os.cpu_count() or 1) // max(1, workers))


@dataclass(frozen=True)
class Task:
    """``function(*args)`` in a worker; ``function`` must be importable (module level)."""

    key: str
    function: Callable[..., None]
    args: tuple[Any, ...] = ()


@dataclass(frozen=True)
class Event:
    """What a worker reports: ``start``, ``done``, ``failed`` (with the reason) or ``interrupted``."""

    kind: str
    key: str
    detail: str | None = None


def _exit_with_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def _interrupt_once(signum: int, frame: Any) -> None:
    """SIGINT's handler in a worker: KeyboardInterrupt at the first, and every later one ignored.

    A terminal's Ctrl-C reaches a worker twice: from its process group, then from the parent's
    forward. The first stops the task, which then records the stop (Optuna writes the trial FAIL, a
    run folder its ``failed: interrupted`` status); a second KeyboardInterrupt landing in that write
    would leave the trial RUNNING or the status half-set.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def _worker(tasks: Any, events: Any, threads: int, parent: int) -> None:
    import torch

    torch.set_num_threads(threads)
    # The parent forwards Ctrl-C and SIGTERM as SIGINT: heard even where the parent started with SIGINT
    # ignored (a shell's background job), so an interrupted task is marked failed, not left running.
    signal.signal(signal.SIGINT, _interrupt_once)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    while (task := tasks.get()) is not None:
        events.put(Event("start", task.key))
        try:
            task.function(*task.args)
            events.put(Event("done", task.key))
        except KeyboardInterrupt:  # later SIGINTs are ignored from here on (_interrupt_once)
            events.put(Event("interrupted", task.key))
            return
        except Exception as error:  # reported to the parent; a run folder's status holds it too
            events.put(Event("failed", task.key, f"{type(error).__name__}: {error}"))


def run_tasks(
    tasks: Sequence[Task],
    workers: int,
    on_event: Callable[[Event], None],
    tick: Callable[[], None] | None = None,
    start: str = "spawn",
) -> None:
    """Run ``tasks`` in order on ``workers`` worker processes, each with :func:`threads_per_worker`
    torch threads; ``on_event`` sees every event, ``tick`` runs about once a second.

    On Ctrl-C every worker gets SIGINT and is joined, then KeyboardInterrupt propagates.

    :param start: the multiprocessing start method. ``spawn`` (the default) is safe everywhere;
        ``fork`` (Linux) skips each worker's own imports (torch, SB3: about 3 s), for a parent that
        has run no parallel torch op and holds no database connection (see :func:`can_fork`).
    """
    context: Any = mp.get_context(start)  # spawn's and fork's contexts have the same API
    if start == "fork":  # a forked child would print the parent's unflushed output a second time
        sys.stdout.flush()
        sys.stderr.flush()
    task_queue, events = context.Queue(), context.Queue()
    for task in tasks:
        task_queue.put(task)
    processes = [
        context.Process(target=_worker, args=(task_queue, events, threads_per_worker(workers), os.getpid()))
        for _ in range(workers)
    ]
    for process in processes:
        task_queue.put(None)
        process.start()
    ended = 0
    try:
        while ended < len(tasks):
            try:
                event = events.get(timeout=1.0)
            except queue.Empty:
                if not any(p.is_alive() for p in processes):
                    raise HarnessError("all workers stopped before their tasks were done") from None
                if tick is not None:
                    tick()
                continue
            ended += event.kind != "start"
            on_event(event)
    except KeyboardInterrupt:
        for process in processes:
            if process.is_alive() and process.pid:
                os.kill(process.pid, signal.SIGINT)
        for process in processes:
            process.join(timeout=30)
        raise
    for process in processes:
        process.join(timeout=30)
