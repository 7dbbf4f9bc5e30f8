"""Files of an MPC ride and of a closed-loop comparison: trace, summary, figures, Markdown.

Renders what :mod:`ebike_ocp.studies.closed_loop` returns (the types of
:mod:`ebike_ocp.plan.results`); runs nothing."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ebike_ocp.io.atomic import write_json_atomic, write_text_atomic
from ebike_ocp.plan.plan import plan_csv_text
from ebike_ocp.plan.results import ClosedLoopComparison, MpcRun
from ebike_ocp.plan.status import status_label
from ebike_ocp.plan.summary import write_summary
from ebike_ocp.report.figures import save_figure
from ebike_ocp.routes import Route
from ebike_ocp.support.durations import format_duration


def actual_vs_plan_figure(run: MpcRun) -> Figure:
    """The ride against the MPC's first plan: elevation, speed, SOF (true and estimated), SOC,
    rider and motor power."""
    t = run.trace.table
    km = t["distance_m"] / 1000.0
    fig, axes = plt.subplots(5, 1, figsize=(11, 11), sharex=True, constrained_layout=True)
    ax_e, ax_v, ax_f, ax_s, ax_p = axes
    ax_e.fill_between(km, t["elevation_m"], t["elevation_m"].min(), color="0.85")
    ax_e.plot(km, t["elevation_m"], color="0.3", lw=0.8)
    ax_e.set_ylabel("elevation (m)")
    for rx in [r.x_m / 1000.0 for r in run.records if r.fallback]:
        ax_e.axvline(rx, color="tab:red", lw=0.6)
    w = max(1, round(2000.0 / max(float(np.median(np.diff(t["distance_m"]))), 1.0)))

    def roll(s: pd.Series) -> pd.Series:
        return s.rolling(w, center=True, min_periods=1).mean()

    tt = format_duration(run.summary["travel_time_s"])
    ft = format_duration(run.summary["first_plan_time_s"])
    ax_v.plot(km, roll(t["v_mps"]) * 3.6, lw=1.0, label=f"MPC ride ({tt})")
    ax_v.plot(km, roll(t["first_plan_v_mps"]) * 3.6, lw=1.0, ls="--", label=f"first plan ({ft})")
    ax_v.set_ylabel("speed (km/h), 2 km means")
    ax_v.legend(loc="lower right", fontsize=8)
    ax_f.plot(km, t["sof"], lw=0.8, label="true (plant)")
    ax_f.plot(km, t["sof_estimate"], lw=0.8, ls=":", label="estimated (controller)")
    ax_f.plot(km, t["first_plan_sof"], lw=0.8, ls="--", label="first plan")
    ax_f.set_ylabel("SOF (-)")
    ax_f.legend(loc="lower right", fontsize=8)
    ax_s.plot(km, t["soc"], lw=0.8, label="ride")
    ax_s.plot(km, t["planned_soc"], lw=0.6, alpha=0.7, label="plan in force")
    ax_s.plot(km, t["first_plan_soc"], lw=0.8, ls="--", label="first plan")
    ax_s.set_ylabel("SOC (-)")
    ax_s.legend(loc="upper right", fontsize=8)
    ax_p.plot(km, roll(t["p_rider_w"]), lw=1.0, label="rider")
    ax_p.plot(km, roll(t["p_em_w"]), lw=1.0, label="motor (> 0 assist)")
    ax_p.set_ylabel("power (W), 2 km means")
    ax_p.set_xlabel("distance (km)")
    ax_p.legend(loc="lower right", fontsize=8)
    sc = run.summary["scenario"]["name"]
    fig.suptitle(f"{run.summary['route']}: MPC under scenario '{sc}' against its first plan")
    return fig


def replan_times_figure(run: MpcRun) -> Figure:
    """Wall time of every re-plan along the route (failures in red), with its histogram."""
    rec = run.records
    fig, (ax, ah) = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True,
                                 gridspec_kw={"width_ratios": [3, 1]})
    x = np.array([r.x_m / 1000.0 for r in rec])
    y = np.array([r.wall_time_s for r in rec])
    bad = np.array([r.fallback for r in rec], dtype=bool)
    if len(rec):
        ax.plot(x[~bad], y[~bad], ".", ms=4, label="converged")
        if bad.any():
            ax.plot(x[bad], y[bad], "x", color="tab:red", label="fallback (last plan kept)")
        s = run.summary
        ax.axhline(s["replan_time_median_s"], color="0.4", ls="--", lw=0.8,
                   label=f"median {s['replan_time_median_s']:.3f} s")
        ax.axhline(s["replan_time_p95_s"], color="0.4", ls=":", lw=0.8,
                   label=f"95th {s['replan_time_p95_s']:.3f} s")
        ah.hist(y, bins=30, orientation="horizontal", color="tab:blue", alpha=0.7)
    ax.set_xlabel("distance (km)")
    ax.set_ylabel("re-plan wall time (s)")
    ax.legend(fontsize=8)
    ah.set_xlabel("re-plans")
    return fig


def write_mpc_outputs(run: MpcRun, out_dir: str | Path, *, figures: bool = True,
                      route: Route | None = None) -> dict[str, Path]:
    """trace: plan.csv (plan schema + planned/first-plan/estimate columns), summary.json,
    replans.csv, mpc.png, replan_times.png; with ``route`` (one with positions) the trace's
    rows get their positions and track.csv the route's, as a plan's (so that ``export`` and
    ``review`` take an MPC ride's folder too). The summary gets the motor's heat figures of
    the ride (``motor_temp_max_c``, ``motor_temp_limit_c``, ``motor_heat``: in place, as a
    simulated plan's by :func:`~ebike_ocp.report.plan_files.write_plan_outputs`)."""
    # (here: plan.table reads the route through the model, and metrics.motor_heat the model's
    # thermal equations, which a report's import must not)
    from ebike_ocp.metrics.motor_heat import attach_motor_heat
    from ebike_ocp.plan.table import add_positions, route_track_table

    out = Path(out_dir)
    table = attach_motor_heat(run.trace.table, run.summary)  # the simulator's own T_m
    table = table if route is None else add_positions(table, route)
    track = route_track_table(route) if route is not None else None
    figs = {}
    if figures:
        figs = {"figure": (actual_vs_plan_figure(run), out / "mpc.png"),
                "replan_figure": (replan_times_figure(run), out / "replan_times.png")}
    paths: dict[str, Path] = {"plan": out / "plan.csv", "summary": out / "summary.json",
                              "replans": out / "replans.csv"}
    write_text_atomic(paths["plan"], plan_csv_text(table))
    if track is not None:
        paths["track"] = out / "track.csv"
        write_text_atomic(paths["track"], track.to_csv(index=False, float_format="%.7f"))
    write_summary(paths["summary"], run.summary)
    rec = pd.DataFrame([dataclasses.asdict(r) for r in run.records])
    write_text_atomic(paths["replans"], rec.to_csv(index=False, float_format="%.6g"))
    for key, (fig, path) in figs.items():
        paths[key] = save_figure(fig, path)
        plt.close(fig)
    return paths


def comparison_markdown(comp: ClosedLoopComparison) -> str:
    """A short report: scenario, table of travel times and breaches, the MPC's replan times."""
    df = comp.table()
    sc = comp.scenario
    s = comp.mpc.summary
    fac = s["rider_factor_estimate"]
    lines = [
        f"## {comp.route.name}: scenario `{sc['name']}`",
        "",
        f"{sc['description']}.",
        "",
        "| strategy | status | travel time | vs open loop | final SOC "
        "| rider over-asked: steps / s / steps > 1 % / > 5 % / max"
        " | battery empty (s, from km) |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in df.iterrows():
        empty = (f"{r.battery_empty_time_s:.0f} s from {r.battery_empty_at_km:.1f} km"
                 if r.battery_empty_time_s > 0 else "never")
        lines.append(
            f"| {r.label} | {status_label(r.status)} | {format_duration(r.travel_time_s)} | "
            f"{r.vs_open_loop_pct:+.1f} % | {r.final_soc:.3f} | "
            f"{int(r.rider_overask_steps)} / {r.rider_overask_time_s:.0f} / "
            f"{int(r.rider_overask_over_1pct_steps)} / {int(r.rider_overask_over_5pct_steps)} / "
            f"{r.rider_overask_max_pct:.1f} % | {empty} |"
        )
    lines += [
        "",
        f"MPC: {s['replans']} re-plans ({s['replans_on_drift']} on drift), "
        f"{s['fallbacks']} fallbacks; re-plan time median {s['replan_time_median_s']:.3f} s, "
        f"95th {s['replan_time_p95_s']:.3f} s, max {s['replan_time_max_s']:.3f} s; "
        f"closed loop {s['closed_loop_wall_time_s']:.0f} s wall time "
        f"(setup {s['setup_time_s']:.1f} s); clipped deliveries seen by the estimator "
        f"{s['sof_estimator_corrections']}; rider identified as "
        f"{', '.join(f'{k} x {v:.3f}' for k, v in fac.items())} of the nominal rider.",
    ]
    for n in comp.notes:
        lines.append(f"\nNote: {n}")
    return "\n".join(lines) + "\n"


def comparison_record(comp: ClosedLoopComparison) -> dict[str, Any]:
    return {
        "route": comp.route.name,
        "scenario": comp.scenario,
        "rows": comp.table().to_dict(orient="records"),
        "mpc": {k: v for k, v in comp.mpc.summary.items() if k != "params"},
        "notes": comp.notes,
    }


def write_comparison_outputs(comp: ClosedLoopComparison, out_dir: str | Path, *,
                             route: Route | None = None) -> dict[str, Path]:
    """comparison.csv, comparison.json, comparison.md (plus the MPC ride's own files, with
    the positions of ``route`` as :func:`write_mpc_outputs` gives them)."""
    out = Path(out_dir)
    paths = write_mpc_outputs(comp.mpc, out, route=route)
    df = comp.table()
    paths["comparison_csv"] = out / "comparison.csv"
    paths["comparison_json"] = out / "comparison.json"
    paths["comparison_md"] = out / "comparison.md"
    write_text_atomic(paths["comparison_csv"], df.to_csv(index=False, float_format="%.6g"))
    write_json_atomic(paths["comparison_json"], comparison_record(comp))
    write_text_atomic(paths["comparison_md"], comparison_markdown(comp))
    return paths


def results_summary_markdown(records: list[dict[str, Any]]) -> str:
    """One row per scenario from the records of :func:`comparison_record`: every strategy's
    travel time, and the MPC's re-plan times, fallbacks, over-asks and identified rider."""

    def cell(row: dict[str, Any]) -> str:
        t = format_duration(row["travel_time_s"])
        return t if row["status"] == "finished" else f"{t} (DNF)"

    head = ("| scenario | open loop | MPC | MPC vs open loop | DP table | aggressive | "
            "conservative | re-plans (drift) | fallbacks | re-plan median / 95th / max (s) | "
            "closed loop (s) | MPC over-asked: steps / s (> 1 %, > 5 %, max) | "
            "MPC battery empty | rider identified (k, R, MVC) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for rec in records:
        rows = {r["strategy"]: r for r in rec["rows"]}
        m = rec["mpc"]
        b = m["breaches"]
        f = m["rider_factor_estimate"]
        dp = cell(rows["dp-table"]) if "dp-table" in rows else "-"
        lines.append(
            f"| `{rec['scenario']['name']}` | {cell(rows['open-loop'])} | {cell(rows['mpc'])} | "
            f"{rows['mpc']['vs_open_loop_pct']:+.1f} % | {dp} | {cell(rows['aggressive'])} | "
            f"{cell(rows['conservative'])} | {m['replans']} ({m['replans_on_drift']}) | "
            f"{m['fallbacks']} | {m['replan_time_median_s']:.3f} / {m['replan_time_p95_s']:.3f} "
            f"/ {m['replan_time_max_s']:.3f} | {m['closed_loop_wall_time_s']:.0f} | "
            f"{b['rider_overask_steps']} / {b['rider_overask_time_s']:.0f} "
            f"({b['rider_overask_over_1pct_steps']}, {b['rider_overask_over_5pct_steps']}, "
            f"{100 * b['rider_overask_max_rel']:.1f} %) | {b['battery_empty_time_s']:.0f} s | "
            f"{', '.join(f'{v:.3f}' for v in f.values())} |"
        )
    return "\n".join(lines) + "\n"
