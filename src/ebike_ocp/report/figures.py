"""Plan figures in the style of the paper's Figs. 5-7: profile, speed, SOF, SOC and powers."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are files; never open a window
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ebike_ocp.io.atomic import atomic_path
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.status import status_label
from ebike_ocp.report.figure_process import PLAN_DPI
from ebike_ocp.support.durations import format_duration

MPS_TO_KMH = 3.6


def plot_plans(
    plans: Sequence[Plan], labels: Sequence[str], *, title: str = ""
) -> Figure:
    """One figure, five stacked panels against distance (km); several plans overlaid."""
    fig, axes = plt.subplots(5, 1, figsize=(11, 11), sharex=True, constrained_layout=True)
    ax_elev, ax_v, ax_sof, ax_soc, ax_p = axes
    base = plans[0].table
    km0 = base["distance_m"] / 1000.0
    ax_elev.fill_between(km0, base["elevation_m"], base["elevation_m"].min(), color="0.85")
    ax_elev.plot(km0, base["elevation_m"], color="0.3", lw=0.8)
    ax_elev.set_ylabel("elevation (m)")
    for plan, label in zip(plans, labels, strict=True):
        t = plan.table
        km = t["distance_m"] / 1000.0
        tag = f"{label} ({format_duration(plan.travel_time_s)})"
        window = _smoothing_rows(t["distance_m"])
        line = ax_v.plot(km, _rolling(t["v_mps"], window) * MPS_TO_KMH, lw=1.0, label=tag)[0]
        if window > 1 and len(plans) == 1:
            ax_v.plot(km, t["v_mps"] * MPS_TO_KMH, lw=0.4, alpha=0.35, color=line.get_color())
        ax_sof.plot(km, t["sof"], lw=0.8)
        ax_soc.plot(km, t["soc"], lw=0.8)
        if len(plans) == 1:
            for col, name in (("p_rider_w", "rider"), ("p_em_w", "motor (> 0 assist)")):
                seg = ax_p.plot(km, _rolling(t[col], window), lw=1.0, label=name)[0]
                if window > 1:
                    ax_p.plot(km, t[col], lw=0.4, alpha=0.35, color=seg.get_color())
        else:
            ax_p.plot(km, _rolling(t["p_rider_w"] + t["p_em_w"], window), lw=0.8)
    v_max = plans[0].summary.get("params", {}).get("limits", {}).get("v_max_mps")
    if v_max:
        ax_v.axhline(v_max * MPS_TO_KMH, color="0.5", ls=":", lw=0.8)
    ax_v.set_ylabel("speed (km/h)")
    if _smoothing_rows(base["distance_m"]) > 1:
        ax_v.set_title("bold: 2 km means; faint: every mesh node", fontsize=8, loc="right")
    ax_v.legend(loc="lower right", fontsize=8)
    ax_sof.set_ylabel("SOF (-)")
    ax_sof.set_ylim(-0.02, 1.02)
    ax_soc.set_ylabel("SOC (-)")
    ax_soc.set_ylim(-0.02, 1.02)
    ax_p.set_ylabel("rider + motor (W)" if len(plans) > 1 else "power (W)")
    ax_p.axhline(0.0, color="0.5", lw=0.5)
    if len(plans) == 1:
        ax_p.legend(loc="lower right", fontsize=8)
    ax_p.set_xlabel("distance (km)")
    for ax in axes:
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


SMOOTHING_SPAN_M = 2000.0  # long routes: bold lines are 2 km means, faint lines the raw nodes
SMOOTH_ABOVE_M = 40_000.0


def _smoothing_rows(distance_m: pd.Series) -> int:
    """Rows in a 2 km window on routes longer than 40 km; 1 (no smoothing) otherwise."""
    d = distance_m.to_numpy(float)
    if len(d) < 3 or d[-1] < SMOOTH_ABOVE_M:
        return 1
    return max(1, round(SMOOTHING_SPAN_M / float(np.median(np.diff(d)))))


def _rolling(values: pd.Series, window: int) -> pd.Series:
    return values if window <= 1 else values.rolling(window, center=True, min_periods=1).mean()


def plot_plan(plan: Plan, *, title: str = "") -> Figure:
    """The figure of one plan; the title defaults to its method, status and travel time."""
    s = plan.summary
    bike = s.get("ebike", {}).get("name", "")
    goal = s.get("goal", {}).get("description", "")
    title = title or (
        f"{s.get('route', '')}: {s.get('method', '')} plan, {status_label(s.get('status'))}, "
        f"travel time {format_duration(plan.travel_time_s)}"
        + (f"\nbike {bike}" if bike else "") + (f"; {goal}" if goal else "")
    )
    return plot_plans([plan], [str(s.get("method", "plan"))], title=title)


def figure_png(fig: Figure, *, dpi: int = PLAN_DPI) -> bytes:
    """``fig`` as PNG bytes (the bytes :func:`save_figure` writes), closed."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format="png")
    plt.close(fig)
    return buf.getvalue()


def save_figure(fig: Figure, path: str | Path, *, dpi: int = PLAN_DPI) -> Path:
    """Save ``fig`` as PNG atomically and close it."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path
