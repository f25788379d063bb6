"""The one error type for bad input: its message is one line that says what to fix."""

from __future__ import annotations


class HarnessError(Exception):
    """Bad input from the user: the message is one line that says what to fix."""
