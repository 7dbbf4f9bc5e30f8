"""The exports in one plan folder agree: ``export`` with a new start, new sections or a new
FTP renders the folder's other exports that depend on them again, in the same commit, and
says so in one line; the options are recorded in the set's manifest (``export``), and an
export that does not give them keeps the folder's (cli/export_cmd.py, export/options.py)."""

from __future__ import annotations

import datetime as dt
import json
import re
import shutil
from pathlib import Path

import fitdecode
import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.export.options import ExportOptions, differences
from ebike_ocp.io.atomic import MANIFEST_NAME


@pytest.fixture(scope="module")
def evening(short_climb_csv: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 5-km climb planned with every export, for an evening start."""
    out = tmp_path_factory.mktemp("evening") / "plan"
    assert main(["optimize", str(short_climb_csv), "--dx", "500", "--start", "2027-06-15T20:00",
                 "--export", "all", "-q", "--out", str(out)]) == 0
    return out


@pytest.fixture
def folder(evening: Path, tmp_path: Path) -> Path:
    """A copy of the evening plan's folder (its manifest too) for one test to change."""
    return Path(shutil.copytree(evening, tmp_path / "plan"))


def export(args: list[str], capsys: pytest.CaptureFixture[str]) -> list[str]:
    assert main(["export", *args, "-q"]) == 0
    return capsys.readouterr().out.splitlines()


def gpx_start(folder: Path) -> str:
    return re.search(r"<time>([^<]+)</time>", (folder / "plan.gpx").read_text()).group(1)


def fit_start(folder: Path) -> dt.datetime:
    with fitdecode.FitReader(str(folder / "course.fit")) as reader:
        for frame in reader:
            if isinstance(frame, fitdecode.FitDataMessage) and frame.name == "record":
                return frame.get_value("timestamp")
    raise AssertionError("no record in course.fit")


def manifest(folder: Path) -> dict:
    return json.loads((folder / MANIFEST_NAME).read_text())


def test_the_plans_own_exports_record_their_options(evening: Path) -> None:
    record = manifest(evening)["export"]
    assert record["start"]["start_time"] == "2027-06-15T20:00:00-07:00"
    assert record["start"]["time_zone"] == "America/Los_Angeles"
    assert {k: record[k] for k in ("min_section_km", "max_section_km", "section_km",
                                   "climb_gain_m", "ftp_w")} == {
        "min_section_km": 2.0, "max_section_km": 10.0, "section_km": None,
        "climb_gain_m": 150.0, "ftp_w": None}


def test_a_new_start_renders_the_other_exports_again(folder: Path, capsys) -> None:
    assert gpx_start(folder) == "2027-06-15T20:00:00-07:00"
    lines = export([str(folder), "--start", "2027-06-15T06:00", "--format", "page"], capsys)
    assert lines[0] == ("re-rendered course.fit, workout.fit, plan.gpx, plan.zwo with the new "
                        "start (2027-06-15 20:00 -> 2027-06-15 06:00), so that the folder's "
                        "exports agree")
    assert gpx_start(folder) == "2027-06-15T06:00:00-07:00"
    assert fit_start(folder) == dt.datetime(2027, 6, 15, 13, 0, tzinfo=dt.UTC)
    assert "start Tue 2027-06-15 06:00" in (folder / "cues.md").read_text()
    m = manifest(folder)
    assert m["command"] == "optimize" and "plan.gpx" in m["files"]
    assert m["export"]["start"]["start_time"] == "2027-06-15T06:00:00-07:00"
    # the next export keeps the folder's start, and renders only what it is asked for
    before = (folder / "course.fit").read_bytes()
    lines = export([str(folder), "--format", "gpx"], capsys)
    assert lines == [f"wrote {folder}/cues.csv, {folder}/cues.md, {folder}/cues.html, "
                     f"{folder}/plan.gpx"]
    assert gpx_start(folder) == "2027-06-15T06:00:00-07:00"
    assert (folder / "course.fit").read_bytes() == before


def test_new_sections_render_every_export_again(folder: Path, capsys) -> None:
    lines = export([str(folder), "--section-km", "1", "--format", "page"], capsys)
    assert lines[0].startswith("re-rendered course.fit, workout.fit, plan.gpx, plan.zwo with "
                               "the new sections")
    n = len(pd.read_csv(folder / "cues.csv"))
    assert n == 5
    assert (folder / "plan.gpx").read_text().count("<wpt ") == n
    assert (folder / "plan.zwo").read_text().count("<SteadyState") == n
    assert manifest(folder)["export"]["section_km"] == 1.0
    # 0: by terrain again
    lines = export([str(folder), "--section-km", "0", "--format", "page"], capsys)
    assert "the new sections" in lines[0] and manifest(folder)["export"]["section_km"] is None
    assert (folder / "plan.gpx").read_text().count("<wpt ") == len(pd.read_csv(
        folder / "cues.csv")) != n


def test_a_new_ftp_renders_the_zwift_workout_alone(folder: Path, capsys) -> None:
    gpx = (folder / "plan.gpx").read_bytes()
    lines = export([str(folder), "--ftp", "250", "--format", "page"], capsys)
    assert lines[0] == ("re-rendered plan.zwo with the new FTP, so that the folder's exports "
                        "agree")
    assert "FTP 250 W" in (folder / "plan.zwo").read_text()
    assert (folder / "plan.gpx").read_bytes() == gpx


def test_exports_made_before_the_record_are_rendered_again(folder: Path, capsys) -> None:
    m = manifest(folder)
    del m["export"]
    (folder / MANIFEST_NAME).write_text(json.dumps(m))
    lines = export([str(folder), "--format", "page"], capsys)
    assert lines[0] == ("re-rendered course.fit, workout.fit, plan.gpx, plan.zwo with this "
                        "export's options (the folder's manifest recorded none), so that the "
                        "folder's exports agree")
    assert "export" in manifest(folder)


def test_an_export_elsewhere_keeps_the_folders_options(folder: Path, tmp_path: Path,
                                                       capsys) -> None:
    export([str(folder), "--start", "2027-06-15T06:00", "--format", "page"], capsys)
    other = tmp_path / "other"
    lines = export([str(folder), "--format", "gpx", "--out", str(other)], capsys)
    assert len(lines) == 1 and gpx_start(other) == "2027-06-15T06:00:00-07:00"
    assert manifest(other)["command"] == "export"
    assert manifest(other)["export"]["start"]["start_time"] == "2027-06-15T06:00:00-07:00"


def test_a_refused_export_changes_nothing(folder: Path, capsys) -> None:
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert main(["export", str(folder), "--section-km", "-1", "--format", "page"]) == 2
    assert main(["export", str(folder), "--ftp", "-5", "--format", "page"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 2, err
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_a_record_reads_back_and_says_what_changed() -> None:
    assert ExportOptions.from_record(None) is None
    assert ExportOptions.from_record({"start": None, "min_section_km": "2"}) is None
    opts = ExportOptions().given(section_km=5.0, ftp_w=0.0)
    assert opts.section_km == 5.0 and opts.ftp_w is None
    record = opts.record(None)
    assert ExportOptions.from_record(record) == opts
    assert differences(record, record) == []
    other = {**record, "ftp_w": 250.0}
    assert differences(record, other) == ["the new FTP"]
    assert differences(record, other, "gpx") == [] and differences(record, other, "zwo")


def test_the_command_lines_defaults_are_the_renderers() -> None:
    """export.options holds the defaults the command line shows without importing the
    renderers; the sections take theirs from it, and the climb gain is routes.climbs's."""
    from ebike_ocp.export import options, sections
    from ebike_ocp.routes.climbs import MIN_GAIN_M

    assert sections.DEFAULT_MIN_LENGTH_M == 1000.0 * options.MIN_SECTION_KM
    assert sections.DEFAULT_MAX_LENGTH_M == 1000.0 * options.MAX_SECTION_KM
    assert options.CLIMB_GAIN_M == MIN_GAIN_M
