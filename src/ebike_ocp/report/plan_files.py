"""Write a plan's files: plan.csv, summary.json, plan.png (each atomically)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from ebike_ocp.io.atomic import write_text_atomic, write_with_atomic
from ebike_ocp.io.provenance import provenance
from ebike_ocp.metrics.followable import attach_rider_power_steps
from ebike_ocp.metrics.intensity import attach_intensity
from ebike_ocp.metrics.motor_heat import attach_motor_heat
from ebike_ocp.plan.plan import Plan, plan_csv_text
from ebike_ocp.plan.table import add_positions, route_track_table
from ebike_ocp.report.figure_process import PLAN_DPI, FigureProcess
from ebike_ocp.routes import Route


def write_plan_outputs(
    plan: Plan, out_dir: str | Path, *, figure: bool = True, route: Route | None = None,
    figures: FigureProcess | None = None,
) -> dict[str, Path]:
    """Write the plan table, summary and (optionally) figure into ``out_dir``.

    With ``route``, the table gains the position of each row (``lat_deg``, ``lon_deg``, when
    the route has positions), ``track.csv`` the route's own finer positions (what exports
    draw, so they follow the road between rows), and the summary a ``reproduce`` block
    (versions, the route file's hash, the command line; see
    :func:`ebike_ocp.io.provenance.provenance`).
    The figure is drawn before anything is written, so a failure leaves no partial output:
    by ``figures`` (:mod:`ebike_ocp.report.figure_process`) while the tables' text is made,
    or here if there is none or it fails.
    """
    if len(plan.table) >= 2:  # every plan's NP, IF, TSS, VI, work (ebike_ocp.metrics.intensity)
        attach_intensity(plan.summary, *plan.rider_power_record())
    # the motor's temperature on the plan (evaluated, not modelled: ebike_ocp.metrics.motor_heat)
    plan = dataclasses.replace(plan, table=attach_motor_heat(plan.table, plan.summary))
    # can a rider follow it: its rider-power steps (ebike_ocp.metrics.followable)
    attach_rider_power_steps(plan.table, plan.summary)
    if route is not None:
        plan = dataclasses.replace(plan, table=add_positions(plan.table, route),
                                   summary={**plan.summary, "reproduce": provenance(route.source)})
    drawing = figure and figures is not None and figures.draw(plan)
    track = route_track_table(route) if route is not None else None
    track_csv = (None if track is None else
                 track.to_csv(index=False, float_format="%.7f", columns=list(track.columns)))
    table_csv = plan_csv_text(plan.table)
    png = figures.png() if drawing and figures is not None else None
    fig = _plan_figure(plan) if figure and png is None else None
    paths = plan.write(out_dir, table_csv=table_csv)
    if track_csv is not None:
        paths["track"] = Path(out_dir) / "track.csv"
        write_text_atomic(paths["track"], track_csv)
    elif (Path(out_dir) / "track.csv").is_file():
        (Path(out_dir) / "track.csv").unlink()  # a former plan's: not of this route
    if png is not None:
        paths["figure"] = Path(out_dir) / "plan.png"
        write_with_atomic(paths["figure"], lambda f: f.write(png))
    elif fig is not None:
        from ebike_ocp.report.figures import save_figure

        paths["figure"] = save_figure(fig, Path(out_dir) / "plan.png", dpi=PLAN_DPI)
    return paths


def _plan_figure(plan: Plan) -> Any:
    """The plan's figure drawn in this process (matplotlib imported here, on first use)."""
    from ebike_ocp.report.figures import plot_plan

    return plot_plan(plan)
