"""``ebike-ocp route info``: what a route file holds once loaded."""

from __future__ import annotations

import typer

from ebike_ocp.cli import route_app
from ebike_ocp.cli.common import resolve_route
from ebike_ocp.errors import InputError
from ebike_ocp.io.json_text import json_text


@route_app.command("info")
def route_info(
    route: str = typer.Argument(..., help="Route file (GPX, CSV, TCX, FIT) or bundled name."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    climb_gain: float = typer.Option(
        150.0, "--climb-gain-m", help="List the climbs of this gain or more, m (30 m "
        "hysteresis; the cue sheet's sections start at their feet and end at their tops)."),
) -> None:
    """Distance, climbing, grades, the climbs and what the loader did."""
    if not (climb_gain > 0.0):
        raise InputError(f"--climb-gain-m must be positive, got {climb_gain:g}")
    rte = resolve_route(route)
    from ebike_ocp.routes.climbs import find_climbs  # numpy: once the route is read
    summary = rte.summary()
    summary["climbs"] = [c.to_dict(rte.distance_m, rte.elevation_m) for c in
                         find_climbs(rte.distance_m, rte.elevation_m, min_gain_m=climb_gain)]
    if as_json:
        typer.echo(json_text(summary))
        return
    typer.echo(f"route        {summary['name']}  ({summary['source']})")
    typer.echo(f"distance     {summary['distance_m'] / 1000:.2f} km")
    typer.echo(
        f"climbing     {summary['climbing_m']:.0f} m  (descent {summary['descent_m']:.0f} m)"
    )
    typer.echo(
        f"elevation    {summary['elevation_min_m']:.0f} .. {summary['elevation_max_m']:.0f} m"
    )
    typer.echo(
        f"grade        max {100 * summary['max_grade']:.1f} %, "
        f"min {100 * summary['min_grade']:.1f} % (mean over 200 m)"
    )
    for i, c in enumerate(summary["climbs"], 1):
        parts = c["parts"]
        typer.echo(
            f"climb {i:<6} km {c['start_m'] / 1000:.1f}-{c['end_m'] / 1000:.1f}: "
            f"{c['gain_m']:.0f} m at {c['grade_pct']:.1f} %"
            + (" (" + ", ".join(f"{round(p['grade_pct'], 1) + 0.0:.1f} % to km "
                                f"{p['end_m'] / 1000:.1f}"
                                for p in parts) + ")" if len(parts) > 1 else ""))
    for note in summary.get("notes", []):
        typer.echo(f"note         {note}")
