"""The comparison of strategies on one route as a table (CSV, Markdown, like the paper's
Table IV) and figures (one per strategy in the style of Figs. 5-7, one overlay)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.checks import constraint_report
from ebike_ocp.io import write_text_atomic
from ebike_ocp.params import Params
from ebike_ocp.plan import Plan
from ebike_ocp.report.figures import plot_plan, plot_plans, save_figure

FINISHED_STATUSES = ("finished", "optimal", "acceptable")


def hmm(seconds: float) -> str:
    """'h:mm' (the paper's Table IV format)."""
    if not math.isfinite(seconds):
        return "n/a"
    m = round(seconds / 60.0)
    return f"{m // 60}:{m % 60:02d}"


def _metrics(name: str, label: str, plan: Plan, params: Params) -> dict[str, Any]:
    from ebike_ocp.sim.energy import energy_account

    s = plan.summary
    acct = energy_account(plan, params)
    energy = s.get("energy_wh", {})
    t = plan.travel_time_s
    dist = float(s.get("distance_m", plan.table["distance_m"].iloc[-1]))
    violations = constraint_report(plan, params)
    return {
        "strategy": name,
        "label": label,
        "method": s.get("method", ""),
        "status": s.get("status", ""),
        "finished": s.get("status") in FINISHED_STATUSES,
        "travel_time_s": t,
        "travel_time_hmm": hmm(t),
        "avg_speed_kmh": 3.6 * dist / t if t > 0 else float("nan"),
        "battery_energy_wh": float(energy.get("battery_terminal_wh", acct.battery_terminal_wh)),
        "battery_discharged_wh": float(energy.get("battery_discharged_wh", float("nan"))),
        "rider_work_wh": float(energy.get("rider_work_wh", acct.rider_work_wh)),
        "stops": int(s.get("stops", 0)),
        "rest_time_s": float(s.get("rest_time_s", 0.0)),
        "final_soc": float(s.get("final_soc", plan.table["soc"].iloc[-1])),
        "max_sof": float(s.get("max_sof", plan.table["sof"].max())),
        "clipped_steps": int(s.get("clipped_steps", 0)),
        "drivetrain": s.get("drivetrain_model", ""),
        "worst_constraint_violation": max(violations.values()),
        # the simulator's exact step account if there is one, else the plan table's
        "energy_residual_rel": float(s.get("energy_residual_rel", acct.battery_residual_rel)),
    }


def comparison_table(
    plans: Mapping[str, Plan], labels: Mapping[str, str], params: Params
) -> pd.DataFrame:
    """One row per entry; ``saved_vs_<other>_pct`` = how much less time this entry took than
    <other>, in percent of <other>'s time (negative: it took longer)."""
    rows = [_metrics(n, labels.get(n, n), p, params) for n, p in plans.items()]
    df = pd.DataFrame(rows)
    times = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    for other, t_other in times.items():
        df[f"saved_vs_{other}_pct"] = 100.0 * (t_other - df["travel_time_s"]) / t_other
    return df


def comparison_markdown(df: pd.DataFrame, *, reference: str = "nlp") -> str:
    """A Table-IV-like Markdown table; the saving column is the reference's against each row."""
    ref_t = float(df.loc[df["strategy"] == reference, "travel_time_s"].iloc[0]) if (
        reference in set(df["strategy"])
    ) else float("nan")
    head = (
        f"| strategy | travel time (h:mm) | {reference} saves | avg speed (km/h) | "
        "battery energy (Wh) | rider work (Wh) | stops | rest (min) | final SOC | "
        "clipped steps | status |"
    )
    lines = [head, "|" + "---|" * 11]
    for _, r in df.iterrows():
        if r["strategy"] == reference or not math.isfinite(ref_t):
            saving = "-"
        else:
            saving = f"{100.0 * (r['travel_time_s'] - ref_t) / r['travel_time_s']:.1f} %"
        lines.append(
            f"| {r['label']} | {r['travel_time_hmm']} | {saving} | {r['avg_speed_kmh']:.1f} | "
            f"{r['battery_energy_wh']:.0f} | {r['rider_work_wh']:.0f} | {r['stops']} | "
            f"{r['rest_time_s'] / 60:.0f} | {r['final_soc']:.2f} | {r['clipped_steps']} | "
            f"{r['status']} |"
        )
    return "\n".join(lines) + "\n"


def write_comparison(
    plans: Mapping[str, Plan],
    labels: Mapping[str, str],
    params: Params,
    out_dir: str | Path,
    *,
    reference: str = "nlp",
    title: str = "",
) -> dict[str, Path]:
    """Write comparison.csv, comparison.md, <name>.png per entry and overlay.png."""
    out = Path(out_dir)
    df = comparison_table(plans, labels, params)
    figures = {}
    for name, plan in plans.items():
        s = plan.summary
        fig = plot_plan(plan, title=f"{s.get('route', '')}: {labels.get(name, name)}, "
                                    f"{hmm(plan.travel_time_s)} ({s.get('status', '')})")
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


def savings_summary(df: pd.DataFrame, reference: str = "nlp") -> dict[str, float]:
    """Percent less time of ``reference`` against every other entry."""
    t = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    ref = t[reference]
    return {k: float(100.0 * (v - ref) / v) for k, v in t.items() if k != reference
            and np.isfinite(v)}
