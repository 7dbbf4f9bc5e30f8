"""Write a plan's files: plan.csv, summary.json, plan.png (each atomically)."""

from __future__ import annotations

from pathlib import Path

from ebike_ocp.plan import Plan
from ebike_ocp.report import plot_plan, save_figure


def write_plan_outputs(plan: Plan, out_dir: str | Path, *, figure: bool = True) -> dict[str, Path]:
    """Write the plan table, summary and (optionally) figure into ``out_dir``.

    The figure is drawn before anything is written, so a failure leaves no partial output.
    """
    fig = plot_plan(plan) if figure else None
    paths = plan.write(out_dir)
    if fig is not None:
        paths["figure"] = save_figure(fig, Path(out_dir) / "plan.png")
    return paths
