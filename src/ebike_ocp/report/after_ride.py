"""Figures after the ride: the virtual elevation of a drag fit against the recorded one."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ebike_ocp.ride.fit_drag import DragFit


def plot_virtual_elevation(fit: DragFit) -> Figure:
    """Per ride: recorded elevation and the fitted virtual elevation (each segment with its
    offset) against distance, the left-out stretches shaded; below, their difference."""
    n = len(fit.series)
    fig, axes = plt.subplots(2 * n, 1, figsize=(11, 3.6 * n + 1.5), sharex=False,
                             constrained_layout=True,
                             gridspec_kw={"height_ratios": [3, 1] * n})
    for k, (s, ve) in enumerate(zip(fit.series, fit.virtual_elevation_m, strict=True)):
        ax, ax_r = axes[2 * k], axes[2 * k + 1]
        km = s.distance_m / 1000.0
        ax.plot(km, s.elevation_m, color="0.3", lw=1.0, label="recorded elevation")
        ax.plot(km, ve, color="tab:red", lw=1.0,
                label=f"virtual elevation, CdA {fit.cda.value:.3f} m², Crr {fit.crr.value:.4f}")
        used = np.isfinite(ve)
        for lo, hi in _runs(~used):
            for a in (ax, ax_r):
                a.axvspan(km[lo], km[min(hi, km.size - 1)], color="0.9", lw=0)
        ax_r.plot(km, ve - s.elevation_m, color="tab:red", lw=0.8)
        ax_r.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel("elevation (m)")
        ax_r.set_ylabel("virtual - rec. (m)")
        ax_r.set_xlabel("distance (km); grey: left out (stops, braking, outliers)")
        ax.set_title(f"{s.name}: CdA {fit.cda.value:.3f} m² [{fit.cda.interval(3, ', ')}], "
                     f"Crr {fit.crr.value:.4f} [{fit.crr.interval(4, ', ')}] (95 %), "
                     f"rms {fit.rms_m:.2f} m", fontsize=9)
        ax.legend(loc="best", fontsize=8)
    return fig


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate(([0], mask.astype(int), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))
