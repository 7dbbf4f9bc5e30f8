"""``ebike-ocp export``: the cue sheet and bike-computer files of a plan folder."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_written
from ebike_ocp.cli.options import START_HELP
from ebike_ocp.errors import InputError
from ebike_ocp.export.formats import FORMATS, check_start, parse_formats
from ebike_ocp.io.atomic import add_to_result_set, result_set

if TYPE_CHECKING:
    from ebike_ocp.routes import Route

#: Formats that put the plan on a map (need positions).
MAP_FORMATS = ("fit-course", "gpx")

FORMAT_HELP = f"Comma-separated: {', '.join(FORMATS)}, or all (the cue sheet is always written)."


def export_into(folder: Path, formats: str | None) -> dict[str, Path]:
    """``--export`` of the plan-writing commands: export the plan just written into ``folder``
    (the command's staging folder, so the exports are committed with the plan or not at all);
    the start and its clock times are those the plan's summary.json records."""
    if not formats:
        return {}
    from ebike_ocp.export.writer import export_plan

    _, paths = export_plan(folder, parse_formats(formats))
    return paths


def check_export_options(formats: str | None, start: str | None) -> None:
    """Validate ``--export`` / ``--start`` before any work (a bad value exits 2 at once)."""
    if formats:
        parse_formats(formats)
    check_start(start)


def check_export_route(route: Route, formats: str | None) -> None:
    """Refuse, before any work, map exports of a route without positions."""
    if not formats or route.has_positions:
        return
    needs = [f for f in parse_formats(formats) if f in MAP_FORMATS]
    if needs:
        raise InputError(
            f"--export {', '.join(needs)} needs positions, and route {route.name!r} has none"
            f" ({route.source} has no latitude and longitude)"
        )


@app.command()
def export(
    plan_dir: Path = typer.Argument(..., help="Plan folder (from optimize, dp or simulate)."),
    fmt: str = typer.Option("all", "--format", "-f", help=FORMAT_HELP),
    start: str = typer.Option(None, "--start", help=START_HELP + " Default: the start the "
                              "plan's summary.json records, if any."),
    min_section: float = typer.Option(
        2.0, "--min-section-km", help="Shortest section by terrain, km."),
    max_section: float = typer.Option(
        10.0, "--max-section-km", help="Longest section by terrain, km."),
    every: float = typer.Option(
        None, "--section-km", help="Fixed sections of this length, km (instead of terrain)."),
    climb_gain: float = typer.Option(
        150.0, "--climb-gain-m", help="A climb of this gain or more, m, starts a section at "
        "its foot and ends one at its top (30 m hysteresis; see `route info`); 0: none."),
    ftp: float = typer.Option(
        None, "--ftp", help="FTP for the Zwift workout's relative powers, W (default: the "
                            "rider's threshold, else the plan's mean rider power)."),
    out: Path = typer.Option(None, "--out", help="Output folder (default: PLAN_DIR)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Do not print the cue sheet."),
) -> None:
    """Write the cue sheet (cues.csv, .md, .html) and exports of the plan in PLAN_DIR."""
    formats = parse_formats(fmt)
    if not plan_dir.exists():  # before the renderers (pandas, the FIT SDK) are imported
        raise InputError(f"plan folder {plan_dir} does not exist")
    from ebike_ocp.export.writer import render_plan_exports, write_files

    src = plan_dir if plan_dir.is_dir() else plan_dir.parent
    sheet, files = render_plan_exports(
        plan_dir, formats, start=start, min_length_m=1000.0 * min_section,
        max_length_m=1000.0 * max_section,
        every_m=1000.0 * every if every is not None else None, ftp_w=ftp,
        climb_gain_m=climb_gain if climb_gain != 0.0 else None)
    if out is None or (out.exists() and out.resolve() == src.resolve()):
        # beside the plan: listed in its result set, so a new plan there replaces them
        written = add_to_result_set(src, files)
    else:
        with result_set(out, command="export") as rs:
            staged = write_files(rs.dir, files)
        written = [rs.final(p) for p in staged.values()]
    if not quiet:
        typer.echo(sheet.to_markdown())
    typer.echo(echo_written(written))
