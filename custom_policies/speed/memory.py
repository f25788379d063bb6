"""glibc heap settings for big networks: keep freed blocks instead of page-faulting fresh mmaps.

Gain over glibc's default: 1.35 on the paper CNN's gradient step (the table in
:mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=heap``.
"""

from __future__ import annotations

import ctypes
import sys
from collections.abc import Callable

from custom_policies import speed


def keep_freed_memory() -> bool:
    """Tell glibc to serve large blocks from the heap and keep freed ones (no mmap, no trim).

    Without this every batch's multi-hundred-MB activations and optimizer temporaries are fresh
    mmaps, and first-touch page faults cost more than the arithmetic. The heap then stays at its
    peak size. Returns False, and sets nothing, with ``heap`` off (:mod:`custom_policies.speed`)
    or where glibc's mallopt is not available (other C libraries, macOS).
    """
    if not sys.platform.startswith("linux") or not speed.enabled("heap"):
        return False
    try:
        mallopt: Callable[[int, int], int] = ctypes.CDLL("libc.so.6").mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_max = -1, -4
    return bool(mallopt(m_mmap_max, 0)) and bool(mallopt(m_trim_threshold, 2**62))
