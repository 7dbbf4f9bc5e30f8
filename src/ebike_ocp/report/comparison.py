"""The comparison of strategies on one route as a table (CSV, Markdown, like the paper's
Table IV) and figures (one per strategy in the style of Figs. 5-7, one overlay). The table is
computed by :mod:`ebike_ocp.studies.comparison`; this module renders it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from ebike_ocp.io.atomic import write_text_atomic, write_with_atomic
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.status import status_label
from ebike_ocp.report.figures import figure_png, plot_plan, plot_plans, save_figure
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


def strategy_figure(plan: Plan, label: str) -> Figure:
    """One strategy's figure: its plan, titled with the route, the label, the travel time and
    the status."""
    s = plan.summary
    return plot_plan(plan, title=f"{s.get('route', '')}: {label}, "
                                 f"{format_duration(plan.travel_time_s)} "
                                 f"({status_label(s.get('status'))})")


def strategy_figure_png(plan: Plan, label: str) -> bytes:
    """:func:`strategy_figure` as the PNG :func:`write_comparison` writes (for a process that
    draws it while others work: the bytes are the same as drawn here)."""
    return figure_png(strategy_figure(plan, label))


def write_comparison(
    df: pd.DataFrame,
    plans: Mapping[str, Plan],
    labels: Mapping[str, str],
    out_dir: str | Path,
    *,
    reference: str = "nlp-follow",
    title: str = "",
    pngs: Mapping[str, bytes] | None = None,
) -> dict[str, Path]:
    """Write comparison.csv, comparison.md (from the table ``df`` of
    :func:`ebike_ocp.studies.comparison.comparison_table`), <name>.png per entry and
    overlay.png. ``pngs``: entries' figures drawn already (:func:`strategy_figure_png`),
    written as they are; the others are drawn here."""
    out = Path(out_dir)
    drawn = dict(pngs or {})
    figures = {name: strategy_figure(plan, labels.get(name, name))
               for name, plan in plans.items() if name not in drawn}
    overlay = plot_plans(list(plans.values()), [labels.get(n, n) for n in plans],
                         title=title or "all strategies")
    paths: dict[str, Path] = {"csv": out / "comparison.csv", "md": out / "comparison.md"}
    write_text_atomic(paths["csv"], df.to_csv(index=False, float_format="%.6g"))
    md = comparison_markdown(df, reference=reference)
    write_text_atomic(paths["md"], (f"# {title}\n\n" if title else "") + md)
    for name in plans:
        paths[name] = out / f"{name}.png"
        if name in drawn:
            png = drawn[name]
            write_with_atomic(paths[name], lambda f, png=png: f.write(png))
        else:
            save_figure(figures[name], paths[name])
    paths["overlay"] = save_figure(overlay, out / "overlay.png")
    return paths
