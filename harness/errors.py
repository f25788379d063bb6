"""The one error type for bad input, and the CLI wrapper that turns it into one stderr line and exit 2."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable
from typing import NoReturn


class HarnessError(Exception):
    """Bad input from the user: the message is one line that says what to fix."""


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
