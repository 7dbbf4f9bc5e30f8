"""Plan figures in the style of the paper's Figs. 5-7: profile, speed, SOF, SOC and powers."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are files; never open a window
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ebike_ocp.io import atomic_path  # noqa: E402
from ebike_ocp.plan import Plan, format_duration  # noqa: E402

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
        ax_v.plot(km, t["v_mps"] * MPS_TO_KMH, lw=0.8, label=tag)
        ax_sof.plot(km, t["sof"], lw=0.8)
        ax_soc.plot(km, t["soc"], lw=0.8)
        if len(plans) == 1:
            ax_p.step(km, t["p_rider_w"], where="post", lw=0.6, label="rider")
            ax_p.step(km, t["p_em_w"], where="post", lw=0.6, label="motor (> 0 assist)")
        else:
            ax_p.step(km, t["p_rider_w"] + t["p_em_w"], where="post", lw=0.6)
    v_max = plans[0].summary.get("params", {}).get("limits", {}).get("v_max_mps")
    if v_max:
        ax_v.axhline(v_max * MPS_TO_KMH, color="0.5", ls=":", lw=0.8)
    ax_v.set_ylabel("speed (km/h)")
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


def plot_plan(plan: Plan, *, title: str = "") -> Figure:
    """The figure of one plan; the title defaults to its method, status and travel time."""
    s = plan.summary
    title = title or (
        f"{s.get('route', '')}: {s.get('method', '')} plan, {s.get('status', '')}, "
        f"travel time {format_duration(plan.travel_time_s)}"
    )
    return plot_plans([plan], [str(s.get("method", "plan"))], title=title)


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 110) -> Path:
    """Save ``fig`` as PNG atomically and close it."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path
