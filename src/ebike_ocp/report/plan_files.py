"""Write a plan's files: plan.csv, summary.json, plan.png (each atomically)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ebike_ocp.io.atomic import write_text_atomic
from ebike_ocp.io.provenance import provenance
from ebike_ocp.metrics.followable import attach_rider_power_steps
from ebike_ocp.metrics.intensity import attach_intensity
from ebike_ocp.metrics.motor_heat import attach_motor_heat
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.table import add_positions, route_track_table
from ebike_ocp.report import plot_plan, save_figure
from ebike_ocp.routes import Route


def write_plan_outputs(
    plan: Plan, out_dir: str | Path, *, figure: bool = True, route: Route | None = None
) -> dict[str, Path]:
    """Write the plan table, summary and (optionally) figure into ``out_dir``.

    With ``route``, the table gains the position of each row (``lat_deg``, ``lon_deg``, when
    the route has positions), ``track.csv`` the route's own finer positions (what exports
    draw, so they follow the road between rows), and the summary a ``reproduce`` block
    (versions, the route file's hash, the command line; see
    :func:`ebike_ocp.io.provenance.provenance`).
    The figure is drawn before anything is written, so a failure leaves no partial output.
    """
    if len(plan.table) >= 2:  # every plan's NP, IF, TSS, VI, work (ebike_ocp.metrics.intensity)
        attach_intensity(plan.summary, plan.table["time_s"].to_numpy(),
                         plan.table["p_rider_w"].to_numpy())
    # the motor's temperature on the plan (evaluated, not modelled: ebike_ocp.metrics.motor_heat)
    plan = dataclasses.replace(plan, table=attach_motor_heat(plan.table, plan.summary))
    # can a rider follow it: its rider-power steps (ebike_ocp.metrics.followable)
    attach_rider_power_steps(plan.table, plan.summary)
    if route is not None:
        plan = dataclasses.replace(plan, table=add_positions(plan.table, route),
                                   summary={**plan.summary, "reproduce": provenance(route.source)})
    fig = plot_plan(plan) if figure else None
    track = route_track_table(route) if route is not None else None
    paths = plan.write(out_dir)
    if track is not None:
        paths["track"] = Path(out_dir) / "track.csv"
        write_text_atomic(paths["track"], track.to_csv(
            index=False, float_format="%.7f", columns=list(track.columns)))
    elif (Path(out_dir) / "track.csv").is_file():
        (Path(out_dir) / "track.csv").unlink()  # a former plan's: not of this route
    if fig is not None:
        paths["figure"] = save_figure(fig, Path(out_dir) / "plan.png")
    return paths
