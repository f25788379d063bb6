"""The command-line layer: argparse and errors as one stderr line with exit 2, and Ctrl-C/SIGTERM handling."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType, TracebackType
from typing import Any, NoReturn

from harness.core.errors import HarnessError


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line on stderr with exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)

    def add_overrides(self, help_text: str) -> None:
        """The repeatable ``--set KEY=VALUE`` option (into ``overrides``), as train and reproduce take it."""
        self.add_argument(
            "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=help_text
        )


def run_cli(prog: str, main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run ``main``; a HarnessError becomes ``prog: error: message`` on stderr and exit status 2."""
    try:
        return main(argv)
    except HarnessError as error:
        sys.stderr.write(f"{prog}: error: {' '.join(str(error).split())}\n")
        return 2


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch scheduler's stop, ``kill``), taken the way Ctrl-C is."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def stop_on_sigterm() -> None:
    """Make SIGTERM end a long command as Ctrl-C does: the runs or trials in progress are marked
    failed, the finished ones kept, and the same command resumes. A cluster's scheduler stops a job
    with SIGTERM, and a shell's background job (``nohup ... &``) starts with SIGINT ignored, so
    without this neither could stop a study or a reproduce run cleanly."""
    signal.signal(signal.SIGTERM, _terminate)


def exit_status(stop: KeyboardInterrupt) -> int:
    """130 for Ctrl-C, 143 for SIGTERM (128 + the signal), as a shell reports them."""
    return 128 + (signal.SIGTERM if isinstance(stop, Terminated) else signal.SIGINT)


class HeldStops:
    """Ctrl-C and SIGTERM held back while bookkeeping is written, and let through to the work between.

    Optuna's ``study.optimize`` creates each trial, RUNNING, in ``study.ask`` before the ``try`` around
    the objective, and writes its final state after that ``try``: a KeyboardInterrupt that lands in
    either stretch (TPE samples in ``ask``, so it is not a short one) leaves the trial RUNNING for good.
    Inside ``with HeldStops() as held:`` a SIGINT or SIGTERM is noted, not raised; inside
    ``with held.released():`` (the objective) they act as before, a noted one at once. A stop still
    noted when the outer block ends normally is raised there. Signals whose handler is not a Python
    callable (ignored, or the default kill) are left as they are, and so is a thread other than the
    main one, which Python's signals never reach.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self._handlers: dict[int, Any] = {}
        self._noted: int | None = None
        self._main = threading.current_thread() is threading.main_thread()

    def _note(self, signum: int, frame: FrameType | None) -> None:
        if self._noted is None:
            self._noted = signum

    def _hold(self) -> None:
        if not self._main:
            return
        # read afresh each time: a handler may have changed itself (the pool's one-shot SIGINT)
        self._handlers = {s: h for s in self.SIGNALS if callable(h := signal.getsignal(s))}
        for signum in self._handlers:
            signal.signal(signum, self._note)

    def _release(self, raise_noted: bool = True) -> None:
        for signum, handler in self._handlers.items():
            signal.signal(signum, handler)
        noted, self._noted = self._noted, None
        if raise_noted and noted is not None and noted in self._handlers:
            self._handlers[noted](noted, None)  # the handler it had raises: KeyboardInterrupt, Terminated

    def __enter__(self) -> HeldStops:
        self._hold()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self._release(raise_noted=kind is None)  # an exception already on its way is the stop

    @contextmanager
    def released(self) -> Iterator[None]:
        """The stretch where a stop interrupts the work (raised at once if one was noted before)."""
        try:
            self._release()
            yield
        finally:
            self._hold()
