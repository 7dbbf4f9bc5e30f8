"""Durations as people read them (h:mm:ss), apart from the plan tables (pandas), so that a
command's first lines are printed without importing them."""

from __future__ import annotations

import math


def format_duration(seconds: float) -> str:
    """'h:mm:ss' for a duration in seconds."""
    if not math.isfinite(seconds):
        return "n/a"
    s = round(seconds)
    return f"{s // 3600}:{(s % 3600) // 60:02d}:{s % 60:02d}"
