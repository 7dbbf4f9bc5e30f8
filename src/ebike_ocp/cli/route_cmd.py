"""``ebike-ocp route info``: what a route file holds once loaded."""

from __future__ import annotations

import json

import typer

from ebike_ocp.cli import route_app
from ebike_ocp.cli.common import resolve_route


@route_app.command("info")
def route_info(
    route: str = typer.Argument(..., help="Route file (GPX, CSV, TCX, FIT) or bundled name."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Distance, climbing, grades and what the loader did."""
    summary = resolve_route(route).summary()
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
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
    for note in summary.get("notes", []):
        typer.echo(f"note         {note}")
