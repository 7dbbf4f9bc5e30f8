"""The comparison of strategies on one route as a table (CSV, Markdown, like the paper's
Table IV) and figures (one per strategy in the style of Figs. 5-7, one overlay). The table is
computed by :mod:`ebike_ocp.studies.comparison`; this module renders it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from ebike_ocp.io.atomic import write_text_atomic
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.status import status_label
from ebike_ocp.report.figures import plot_plan, plot_plans, save_figure
from ebike_ocp.support.durations import format_duration


def comparison_markdown(df: pd.DataFrame, *, reference: str = "nlp-follow",
                        estimate: str | None = "nlp") -> str:
    """A Table-IV-like Markdown table; the saving column is the reference's (the optimal
    plan as ridden) against each row, and, in a separate column, the saving the plan's own
    estimate (row ``estimate``) would claim."""

    def time_of(name: str | None) -> float:
        if name is None or name not in set(df["strategy"]):
            return float("nan")
        return float(df.loc[df["strategy"] == name, "travel_time_s"].iloc[0])

    ref_t, est_t = time_of(reference), time_of(estimate)

    def saving(t_ref: float, r: pd.Series, own: str | None) -> str:
        if r["strategy"] == own or not math.isfinite(t_ref):
            return "-"
        return f"{100.0 * (r['travel_time_s'] - t_ref) / r['travel_time_s']:.1f} %"

    head = (
        "| strategy | travel time (h:mm:ss) | optimal, ridden, saves | plan's own estimate "
        "saves | avg speed (km/h) | battery energy (Wh) | rider work (Wh) | stops | "
        "rest (h:mm:ss) | final SOC (%) | clipped steps | status |"
    )
    lines = [head, "|" + "---|" * 12]
    for _, r in df.iterrows():
        lines.append(
            f"| {r['label']} | {format_duration(r['travel_time_s'])} | "
            f"{saving(ref_t, r, reference)} | "
            f"{saving(est_t, r, estimate)} | {r['avg_speed_kmh']:.1f} | "
            f"{r['battery_energy_wh']:.0f} | {r['rider_work_wh']:.0f} | {r['stops']} | "
            f"{format_duration(r['rest_time_s'])} | {100 * r['final_soc']:.1f} | "
            f"{r['clipped_steps']} | "
            f"{status_label(r['status'])} |"
        )
    return "\n".join(lines) + "\n"


def write_comparison(
    df: pd.DataFrame,
    plans: Mapping[str, Plan],
    labels: Mapping[str, str],
    out_dir: str | Path,
    *,
    reference: str = "nlp-follow",
    title: str = "",
) -> dict[str, Path]:
    """Write comparison.csv, comparison.md (from the table ``df`` of
    :func:`ebike_ocp.studies.comparison.comparison_table`), <name>.png per entry and
    overlay.png."""
    out = Path(out_dir)
    figures = {}
    for name, plan in plans.items():
        s = plan.summary
        fig = plot_plan(plan, title=f"{s.get('route', '')}: {labels.get(name, name)}, "
                                    f"{format_duration(plan.travel_time_s)} "
                                    f"({status_label(s.get('status'))})")
        figures[name] = fig
    overlay = plot_plans(list(plans.values()), [labels.get(n, n) for n in plans],
                         title=title or "all strategies")
    paths: dict[str, Path] = {"csv": out / "comparison.csv", "md": out / "comparison.md"}
    write_text_atomic(paths["csv"], df.to_csv(index=False, float_format="%.6g"))
    md = comparison_markdown(df, reference=reference)
    write_text_atomic(paths["md"], (f"# {title}\n\n" if title else "") + md)
    for name, fig in figures.items():
        paths[name] = save_figure(fig, out / f"{name}.png")
    paths["overlay"] = save_figure(overlay, out / "overlay.png")
    return paths
