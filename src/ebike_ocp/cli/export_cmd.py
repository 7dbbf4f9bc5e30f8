"""``ebike-ocp export``: the cue sheet and bike-computer files of a plan folder."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_written
from ebike_ocp.cli.options import START_HELP
from ebike_ocp.errors import InputError
from ebike_ocp.export.formats import FORMATS, check_start, parse_formats
from ebike_ocp.export.options import (
    CLIMB_GAIN_M,
    MAX_SECTION_KM,
    MIN_SECTION_KM,
    ExportOptions,
    differences,
)
from ebike_ocp.io.atomic import add_to_result_set, read_manifest, result_set

if TYPE_CHECKING:
    from ebike_ocp.export.cues import CueSheet
    from ebike_ocp.routes import Route

#: Formats that put the plan on a map (need positions).
MAP_FORMATS = ("fit-course", "gpx")

FORMAT_HELP = f"Comma-separated: {', '.join(FORMATS)}, or all (the cue sheet is always written)."


def export_into(folder: Path, formats: str | None) -> tuple[dict[str, Path], dict[str, Any]]:
    """``--export`` of the plan-writing commands: export the plan just written into ``folder``
    (the command's staging folder, so the exports are committed with the plan or not at all);
    the start and its clock times are those the plan's summary.json records. The paths, and
    the options the manifest records of them (:meth:`ExportOptions.record`; none without
    ``--export``)."""
    if not formats:
        return {}, {}
    from ebike_ocp.export.options import ExportOptions
    from ebike_ocp.export.writer import export_plan

    options = ExportOptions()
    sheet, paths = export_plan(folder, parse_formats(formats), **options.render_options())
    return paths, {"export": options.record(sheet.start)}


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
                              "folder's exports were rendered with (its manifest records "
                              "it), else the one the plan's summary.json records, if any."),
    min_section: float = typer.Option(
        None, "--min-section-km", help="Shortest section by terrain, km (default "
        f"{MIN_SECTION_KM:g}; as the folder's exports, if they were rendered with another)."),
    max_section: float = typer.Option(
        None, "--max-section-km", help="Longest section by terrain, km (default "
        f"{MAX_SECTION_KM:g}; as the folder's exports, if they were rendered with another)."),
    every: float = typer.Option(
        None, "--section-km", help="Fixed sections of this length, km (instead of terrain; "
        "0: by terrain, as without it; kept from the folder's exports if they had it)."),
    climb_gain: float = typer.Option(
        None, "--climb-gain-m", help="A climb of this gain or more, m, starts a section at "
        "its foot and ends one at its top (30 m hysteresis; see `route info`); 0: none "
        f"(default {CLIMB_GAIN_M:g}; as the folder's exports, if rendered with another)."),
    ftp: float = typer.Option(
        None, "--ftp", help="FTP for the Zwift workout's relative powers, W (default: the "
                            "rider's threshold, else the plan's mean rider power; 0: that "
                            "default; kept from the folder's exports if they had one)."),
    out: Path = typer.Option(None, "--out", help="Output folder (default: PLAN_DIR)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Do not print the cue sheet."),
) -> None:
    """Write the cue sheet (cues.csv, .md, .html) and exports of the plan in PLAN_DIR."""
    formats = parse_formats(fmt)
    if not plan_dir.exists():  # before the renderers (pandas, the FIT SDK) are imported
        raise InputError(f"plan folder {plan_dir} does not exist")
    src = plan_dir if plan_dir.is_dir() else plan_dir.parent
    beside = out is None or (out.exists() and out.resolve() == src.resolve())
    given = {"start": start, "min_section_km": min_section, "max_section_km": max_section,
             "section_km": every, "climb_gain_m": climb_gain, "ftp_w": ftp}
    job = _ExportJob.plan(src, formats, given, beside=beside)
    sheet, files = job.render(plan_dir)
    if beside:
        # beside the plan: listed in its result set, so a new plan there replaces them; the
        # folder's other exports re-rendered with them if the options changed (job.stale)
        written = add_to_result_set(src, files, job.record(sheet), since=job.manifest)
    else:
        from ebike_ocp.export.writer import write_files

        with result_set(out, command="export") as rs:
            rs.record.update(job.record(sheet))
            staged = write_files(rs.dir, files)
        written = [rs.final(p) for p in staged.values()]
    if not quiet:
        typer.echo(sheet.to_markdown())
    if job.stale:
        typer.echo(job.stale_line(sheet))
    typer.echo(echo_written(written))


@dataclass
class _ExportJob:
    """What one ``export`` renders: the formats asked for, the options (those given, else
    those the folder's exports were rendered with, else the defaults), and, beside the plan,
    the folder's manifest as read and the exports already in its set that must be rendered
    again (``stale``: formats) because the options differ from those they were made with
    (``before``: the manifest's record of those, where this version reads it)."""

    formats: list[str]
    options: ExportOptions
    manifest: dict[str, Any] | None = None
    existing: list[str] = field(default_factory=list)
    stale: list[str] = field(default_factory=list)
    before: dict[str, Any] | None = None

    @classmethod
    def plan(cls, src: Path, formats: list[str], given: dict[str, Any], *,
             beside: bool) -> _ExportJob:
        """The job: the options given, else those of the plan folder's exports (its manifest
        records them), else the defaults; beside the plan, the exports already in its set."""
        manifest = read_manifest(src)
        record = manifest.get("export") if manifest is not None else None
        recorded = ExportOptions.from_record(record)
        options = (recorded or ExportOptions()).given(**given)
        if not beside:  # a result set of its own: nothing in it to agree with
            return cls(formats, options)
        listed = set(manifest["files"]) if manifest is not None else None
        existing = [f for f, name in FORMATS.items() if (src / name).is_file()
                    and (listed is None or name in listed)]
        return cls(formats, options, manifest, existing,
                   before=record if recorded is not None else None)

    def render(self, plan_dir: Path) -> tuple[CueSheet, dict[str, bytes]]:
        """The cue sheet, and the files of the formats asked for and of the stale ones."""
        from ebike_ocp.export.writer import plan_sheet, render_exports

        options = self.options.render_options()
        ftp_w = options.pop("ftp_w")
        sheet = plan_sheet(plan_dir, **options)
        after = self.record(sheet)["export"]
        self.stale = [f for f in self.existing
                      if f not in self.formats and differences(self.before, after, f)]
        wanted = [f for f in FORMATS if f in self.formats or f in self.stale]
        return sheet, render_exports(sheet, wanted, ftp_w=ftp_w)

    def record(self, sheet: CueSheet) -> dict[str, Any]:
        """The manifest's record of the exports rendered now."""
        return {"export": self.options.record(sheet.start)}

    def stale_line(self, sheet: CueSheet) -> str:
        """One line: which of the folder's exports were rendered again, and why."""
        after = self.record(sheet)["export"]
        why = list(dict.fromkeys(w for f in self.stale
                                 for w in differences(self.before, after, f)))
        return (f"re-rendered {', '.join(FORMATS[f] for f in self.stale)} with "
                f"{' and '.join(why)}, so that the folder's exports agree")


