"""The one error type for bad input, and the CLI wrapper that turns it into one stderr line and exit 2."""

from __future__ import annotations

import argparse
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
