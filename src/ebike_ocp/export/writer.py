"""Write a plan's cue sheet and exports into a folder (everything rendered first, then each
file written atomically, so a failure leaves nothing half-written)."""

from __future__ import annotations

import datetime as dt
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ebike_ocp.day import RideStart
from ebike_ocp.errors import InputError
from ebike_ocp.export.cues import CueSheet, check_sheet
from ebike_ocp.export.fit import course_fit, workout_fit
from ebike_ocp.export.formats import FORMATS
from ebike_ocp.export.gpx import plan_gpx
from ebike_ocp.export.page import plan_page
from ebike_ocp.export.positions import read_track
from ebike_ocp.export.sections import DEFAULT_MAX_LENGTH_M, DEFAULT_MIN_LENGTH_M
from ebike_ocp.export.zwo import plan_zwo
from ebike_ocp.io.atomic import write_with_atomic
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes.climbs import MIN_GAIN_M


def render_exports(
    sheet: CueSheet, formats: Iterable[str], *, ftp_w: float | None = None,
    today: dt.date | None = None,
) -> dict[str, bytes]:
    """File name -> content of the cue sheet and each requested format."""
    check_sheet(sheet)
    renderers: dict[str, Callable[[], bytes]] = {
        "fit-course": lambda: course_fit(sheet, today=today),
        "fit-workout": lambda: workout_fit(sheet, today=today),
        "gpx": lambda: plan_gpx(sheet, today=today).encode("utf-8"),
        "zwo": lambda: plan_zwo(sheet, ftp_w=ftp_w).encode("utf-8"),
        "page": lambda: plan_page(sheet).encode("utf-8"),
    }
    files = {
        "cues.csv": sheet.to_csv().encode("utf-8"),
        "cues.md": sheet.to_markdown().encode("utf-8"),
        "cues.html": sheet.to_html().encode("utf-8"),
    }
    for f in formats:
        files[FORMATS[f]] = renderers[f]()
    return files


def plan_sheet(
    plan_dir: str | Path,
    *,
    start: str | RideStart | None = None,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    max_length_m: float = DEFAULT_MAX_LENGTH_M,
    every_m: float | None = None,
    climb_gain_m: float | None = MIN_GAIN_M,
) -> CueSheet:
    """The cue sheet of the plan in ``plan_dir`` (with its ``track.csv``): its sections and
    its start (``--start`` as typed, a resolved start, or None: summary.json's).

    Raises:
        InputError: unreadable plan or bad option.
    """
    src = Path(plan_dir)
    if not src.exists():
        raise InputError(f"plan folder {src} does not exist")
    plan = Plan.read(src)
    return CueSheet.from_plan(plan, start=start, min_length_m=min_length_m,
                              max_length_m=max_length_m, every_m=every_m,
                              track=read_track(src), climb_gain_m=climb_gain_m)


def render_plan_exports(
    plan_dir: str | Path,
    formats: Iterable[str] = (),
    *,
    ftp_w: float | None = None,
    **options: Any,
) -> tuple[CueSheet, dict[str, bytes]]:
    """Read the plan in ``plan_dir`` (and its ``track.csv``) and render its cue sheet
    (:func:`plan_sheet`, same options) and ``formats``: the sheet, and file name -> content.

    Raises:
        InputError: unreadable plan, bad option, or a format the plan cannot give (a map
            export of a plan without positions).
    """
    sheet = plan_sheet(plan_dir, **options)
    return sheet, render_exports(sheet, formats, ftp_w=ftp_w)


def write_files(folder: str | Path, files: dict[str, bytes]) -> dict[str, Path]:
    """Write each file into ``folder`` atomically; the paths by file name."""
    paths: dict[str, Path] = {}
    for name, content in files.items():
        paths[name] = Path(folder) / name
        write_with_atomic(paths[name], lambda fh, c=content: fh.write(c))
    return paths


def export_plan(
    plan_dir: str | Path,
    formats: Iterable[str] = (),
    *,
    out_dir: str | Path | None = None,
    **options: Any,
) -> tuple[CueSheet, dict[str, Path]]:
    """Render (:func:`render_plan_exports`, same options) and write the cue sheet and
    ``formats`` into ``out_dir`` (default: ``plan_dir``); everything is rendered before the
    first file is written. Returns the sheet and the written paths by file name."""
    sheet, files = render_plan_exports(plan_dir, formats, **options)
    src = Path(plan_dir)
    out = Path(out_dir) if out_dir is not None else (src if src.is_dir() else src.parent)
    return sheet, write_files(out, files)
