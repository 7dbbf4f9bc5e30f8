"""Figure of a rider fit: the files' mean-maximal power against the fitted model curve."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # figures are files; never open a window
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ebike_ocp.model.critical_power import ompd_power_w, power_duration_w
from ebike_ocp.riders.fit import RiderFit
from ebike_ocp.support.durations import rough_duration

_TICKS_S = (5, 15, 60, 300, 1200, 3600, 7200, 14400)


def plot_rider_fit(fit: RiderFit, title: str = "") -> Figure:
    """Two panels: power against duration (log), and the residuals in per cent."""
    fig, (ax, ax_r) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, height_ratios=(3, 1),
                                   constrained_layout=True)
    r = fit.rider
    d = fit.durations_s
    dense = np.geomspace(d[0], max(d[-1], 4 * 3600.0), 300)
    ax.plot(d, fit.mmp_w, "o", ms=3.5, color="0.2", label="mean-maximal power of the files")
    ax.plot(dense, power_duration_w(dense, r), lw=1.6,
            label=(f"fitted model: CP {r.cp_w:.0f} W, W' {r.w_prime_j / 1000:.1f} kJ, "
                   f"P_max {r.p_max_w:.0f} W, A {r.decline_w:.1f} W"
                   + ("" if fit.decline_fitted else " (assumed)")))
    ax.plot(dense, ompd_power_w(dense, r), lw=0.8, ls="--", color="0.5",
            label="omni-domain model as published (kink at 30 min)")
    ax.axhline(r.cp_w, lw=0.6, ls=":", color="0.4")
    ax.axvspan(d[-1], dense[-1], color="0.93", lw=0)
    ax.set_xscale("log")
    ax.set_ylabel("power (W)")
    ax.legend(fontsize=8)
    ax.set_title(title or "rider fit" + ("" if fit.maximal_efforts else
                                         " (no maximal efforts: a lower bound)"))
    ax_r.axhline(0.0, color="0.5", lw=0.6)
    ax_r.plot(d, 100.0 * fit.residuals_w / fit.model_w, "o-", ms=3, lw=0.6)
    ax_r.set_ylabel("data - model (%)")
    ax_r.set_xlabel("duration")
    ticks = [t for t in _TICKS_S if t <= dense[-1]]
    ax_r.set_xticks(ticks, [rough_duration(t, minutes_from=60.0, hours_from=3600.0,
                                           hour_digits=0) for t in ticks])
    return fig
