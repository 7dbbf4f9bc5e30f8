"""What this machine offers a run: the cores it may use."""

from __future__ import annotations

import os


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one, as under
    a container's or a batch scheduler's limits; else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # no affinity on macOS
        return os.cpu_count() or 1
