"""Mean-maximal power: the best mean power over every window of a given duration."""

from __future__ import annotations

import numpy as np


def duration_grid_s(longest_s: float, shortest_s: float = 5.0, per_decade: int = 24) -> np.ndarray:
    """Whole-second durations, log-spaced from ``shortest_s`` to ``longest_s`` inclusive."""
    if longest_s < shortest_s:
        return np.array([float(np.floor(longest_s))]) if longest_s >= 1.0 else np.array([])
    n = max(2, int(np.ceil(per_decade * np.log10(longest_s / shortest_s))) + 1)
    grid = np.unique(np.round(np.geomspace(shortest_s, longest_s, n)))
    return grid[(grid >= 1.0) & (grid <= np.floor(longest_s))]


def record_energy_j(time_s: np.ndarray, power_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The times, s, and the energy done by each of them, J, of a piecewise-constant power
    record: ``power_w[i]`` held from ``time_s[i]`` to ``time_s[i + 1]`` (``time_s`` has one more
    entry than ``power_w``, or as many, the last power then unused)."""
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(power_w, dtype=float)
    if p.size == t.size:
        p = p[:-1]
    if p.size != t.size - 1 or t.size < 2:
        raise ValueError("time_s needs one more entry than power_w (or the same number)")
    return t, np.concatenate([[0.0], np.cumsum(p * np.diff(t))])


def mean_maximal_power_w(
    time_s: np.ndarray, power_w: np.ndarray, durations_s: np.ndarray, *, step_s: float = 1.0
) -> np.ndarray:
    """Mean-maximal power at each duration, W, of a piecewise-constant power record.

    ``power_w[i]`` is the power held from ``time_s[i]`` to ``time_s[i + 1]``: ``time_s`` has
    one more entry than ``power_w`` (or as many, the last power then unused). The energy is
    integrated exactly and windows start every ``step_s`` seconds, so a plan's intervals of
    any length are handled alike; a window longer than the record gets NaN.
    """
    t, energy = record_energy_j(time_s, power_w)  # J at each time_s
    span = t[-1] - t[0]
    starts = np.arange(t[0], t[-1] + 1e-9, step_s)
    e_start = np.interp(starts, t, energy)
    out = np.full(len(durations_s), np.nan)
    for j, d in enumerate(np.asarray(durations_s, dtype=float)):
        if d <= 0 or d > span + 1e-9:
            continue
        s = starts[starts + d <= t[-1] + 1e-9]
        e_end = np.interp(s + d, t, energy)
        out[j] = float(np.max(e_end - e_start[: s.size]) / d)
    return out


def activity_mmp_w(power_1hz_w: np.ndarray, durations_s: np.ndarray) -> np.ndarray:
    """Mean-maximal power of a 1-Hz series (``power_1hz_w[i]`` held over second i), W."""
    p = np.asarray(power_1hz_w, dtype=float)
    t = np.arange(p.size + 1, dtype=float)
    return mean_maximal_power_w(t, p, durations_s)
