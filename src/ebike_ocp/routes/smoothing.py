"""Resampling and smoothing of elevation profiles over distance.

Three operations, applied in this order by the loader:

* :func:`hampel_despike` removes isolated GPS / barometer spikes from the raw points (a robust
  median filter over a distance window): a spike must not become a 40 % grade.
* :func:`uniform_grid` / :func:`resample_linear` put the profile on a uniform distance grid.
* :func:`moving_average` smooths it with a centred moving average of a given length in metres.
  The edges are padded with the end values, so the average never adds climbing.

:func:`first_not_increasing` finds where a distance column stops increasing (the readers and
:meth:`~ebike_ocp.routes.route.Route.from_profile` refuse a profile there).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Scale factor turning a median absolute deviation into a standard deviation (normal data).
_MAD_TO_SIGMA = 1.4826


def first_not_increasing(values: ArrayLike) -> int | None:
    """The first index ``i`` with ``values[i] <= values[i - 1]``; None if the values strictly
    increase."""
    bad = np.flatnonzero(np.diff(np.asarray(values, dtype=np.float64)) <= 0.0)
    return int(bad[0]) + 1 if bad.size else None


def uniform_grid(length_m: float, step_m: float) -> NDArray[np.float64]:
    """Nodes ``0, h, 2h, ..., L`` of ``N = ceil(L / step_m)`` equal intervals ``h = L / N``, m.

    The grid ends exactly at ``length_m``; ``h <= step_m``. ``length_m`` and ``step_m`` must be
    positive.
    """
    if not (length_m > 0.0 and math.isfinite(length_m)):
        raise ValueError(f"route length must be positive and finite, got {length_m!r} m")
    if not (step_m > 0.0 and math.isfinite(step_m)):
        raise ValueError(f"step must be positive and finite, got {step_m!r} m")
    # tolerate rounding: 100.0000000001 / 10 is 10 intervals, not 11
    n = max(1, math.ceil(length_m / step_m * (1.0 - 1e-12)))
    grid = np.linspace(0.0, length_m, n + 1)
    grid[-1] = length_m
    return grid


def resample_linear(
    distance_m: ArrayLike, values: ArrayLike, grid_m: ArrayLike
) -> NDArray[np.float64]:
    """Linear interpolation of ``values`` given at increasing ``distance_m`` onto ``grid_m``.

    Outside the given range the end values are held.
    """
    return np.interp(
        np.asarray(grid_m, dtype=np.float64),
        np.asarray(distance_m, dtype=np.float64),
        np.asarray(values, dtype=np.float64),
    )


def window_samples(window_m: float, step_m: float) -> int:
    """Odd number of grid samples spanning about ``window_m`` at spacing ``step_m`` (>= 1)."""
    if window_m <= 0.0 or step_m <= 0.0:
        return 1
    half = round(window_m / (2.0 * step_m))
    return 2 * int(half) + 1


def moving_average(values: ArrayLike, step_m: float, window_m: float) -> NDArray[np.float64]:
    """Centred moving average over ``window_m`` metres of uniformly spaced samples.

    The window holds :func:`window_samples` samples (``window_m = 100``, ``step_m = 10`` gives 11
    samples, ±50 m). The ends are padded with the first / last value ("nearest"), so the result
    has the same length, the same values for a constant profile, and never more total rise
    (sum of positive differences) than the input. A window of a sample or less returns a copy.
    """
    arr = np.asarray(values, dtype=np.float64)
    size = window_samples(window_m, step_m)
    if size <= 1 or arr.size < 2:
        return arr.copy()
    # A running sum over the edge-padded profile: scipy.ndimage.uniform_filter1d(mode="nearest")
    # to rounding, without its 0.13 s import on every route load. The profile is taken about
    # its first value so the sums stay small against it (no loss of digits on a 4,000 m road).
    half = size // 2
    base = arr[0]
    padded = np.pad(arr - base, half, mode="edge")
    sums = np.concatenate([[0.0], np.cumsum(padded)])
    return base + (sums[size:] - sums[:-size]) / size


HAMPEL_CHUNK_CELLS = 1_000_000  # window cells per vectorised chunk (8 MB)


def hampel_despike(
    distance_m: ArrayLike,
    values: ArrayLike,
    *,
    window_m: float = 100.0,
    n_sigmas: float = 3.0,
    min_deviation: float = 3.0,
    min_points: int = 5,
) -> tuple[NDArray[np.float64], int]:
    """Replace outliers by the median of their neighbourhood (a Hampel filter over distance).

    For each point ``i`` the median ``m`` and median absolute deviation of the values within
    ``±window_m / 2`` metres are taken; the point is a spike if ``|v_i - m|`` exceeds both
    ``n_sigmas`` robust standard deviations (1.4826 MAD) and ``min_deviation`` (in the units of
    ``values``, m for elevation), and is then replaced by ``m``. Steady climbs are untouched: on
    a uniformly sampled straight slope every point is its neighbourhood's median. Windows of
    fewer than ``min_points`` points are left alone: their median says little.

    Returns:
        The filtered values and the number of points replaced.
    """
    d = np.asarray(distance_m, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    out = v.copy()
    n = v.size
    if n < 3:
        return out, 0
    half = window_m / 2.0
    lo = np.searchsorted(d, d - half, side="left")
    hi = np.searchsorted(d, d + half, side="right")
    width = hi - lo
    spike = np.zeros(n, dtype=bool)
    med = np.zeros(n)
    # the windows padded to the widest with NaN, in chunks of about a million cells
    m = int(width.max())
    chunk = max(1, HAMPEL_CHUNK_CELLS // m)
    for start in range(0, n, chunk):
        rows = slice(start, min(n, start + chunk))
        idx = lo[rows, None] + np.arange(m)[None, :]
        windows = np.where(idx < hi[rows, None], v[np.minimum(idx, n - 1)], np.nan)
        med[rows] = np.nanmedian(windows, axis=1)
        dev = np.abs(v[rows] - med[rows])
        mad = np.nanmedian(np.abs(windows - med[rows, None]), axis=1)
        spike[rows] = ((width[rows] >= max(min_points, 3)) & (dev > min_deviation)
                       & (dev > n_sigmas * _MAD_TO_SIGMA * mad))
    out[spike] = med[spike]
    replaced = int(np.count_nonzero(spike))
    return out, replaced


def positive_rise(values: ArrayLike) -> float:
    """Sum of the positive differences between consecutive values (total climbing), m."""
    diff = np.diff(np.asarray(values, dtype=np.float64))
    return float(diff[diff > 0.0].sum())
