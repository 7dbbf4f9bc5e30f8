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


def rough_duration(seconds: float, *, minutes_from: float = 120.0, hours_from: float = 7200.0,
                   hour_digits: int = 1) -> str:
    """A duration in seconds in one unit, as an estimate or an axis tick reads it: seconds
    below ``minutes_from`` s, whole minutes below ``hours_from`` s, else hours with
    ``hour_digits`` decimals ('90 s', '25 min', '2.5 h')."""
    if seconds < minutes_from:
        return f"{seconds:.0f} s"
    if seconds < hours_from:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.{hour_digits}f} h"
