"""``ebike-ocp export`` and ``--export``; no silent overwrite; --version, -h; summary.json
records what reproduces it."""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.export.formats import CUE_FILES, FORMATS
from ebike_ocp.plan.plan import PLAN_COLUMNS
from ebike_ocp.routes import load_route
from ebike_ocp.routes.bundled import bundled_route_path


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_folder_has_positions_track_and_provenance(climb_plan_dir: Path) -> None:
    table = pd.read_csv(climb_plan_dir / "plan.csv")
    assert list(table.columns[: len(PLAN_COLUMNS)]) == list(PLAN_COLUMNS)
    assert table[["lat_deg", "lon_deg"]].notna().all().all()
    assert table["lat_deg"].between(37.8, 38.0).all()  # Marin county
    track = pd.read_csv(climb_plan_dir / "track.csv")
    assert track["distance_m"].iloc[-1] == pytest.approx(table["distance_m"].iloc[-1])
    assert track.shape[0] == load_route("mt-tam-climb").n_nodes  # the route's 10 m grid
    rep = json.loads((climb_plan_dir / "summary.json").read_text())["reproduce"]
    path = bundled_route_path("mt-tam-climb")
    assert rep["route_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert rep["command"].startswith("ebike-ocp optimize mt-tam-climb --out ")
    for key in ("ebike_ocp_version", "casadi_version", "ipopt_version"):
        assert rep[key] and rep[key] != "unknown"
    for name in [*CUE_FILES, *FORMATS.values()]:
        assert (climb_plan_dir / name).stat().st_size > 100, name


def test_export_command_writes_only_what_is_asked(climb_plan_dir: Path, tmp_path: Path,
                                                  capsys) -> None:
    code, out, _ = run(["export", str(climb_plan_dir), "--format", "zwo", "--out",
                        str(tmp_path / "x"), "--section-km", "5", "--start", "06:00"], capsys)
    assert code == 0
    assert "| # |" in out and "06:00" in out  # the Markdown cue sheet on the terminal
    written = sorted(p.name for p in (tmp_path / "x").iterdir() if not p.name.startswith("."))
    assert written == sorted([*CUE_FILES, "plan.zwo"])
    cues = pd.read_csv(tmp_path / "x" / "cues.csv")
    assert list(cues["start_km"]) == pytest.approx([0.0, 5.0, 10.0, 15.0], abs=0.07)  # rows


@pytest.mark.parametrize(("args", "message"), [
    (["--format", "kml"], "unknown export format kml"),
    (["--start", "7h30"], "HH:MM"),
    (["--section-km", "-1"], "must be positive"),
    (["--min-section-km", "5", "--max-section-km", "2"], "must not be shorter"),
])
def test_export_bad_options_exit_2_and_write_nothing(
    climb_plan_dir: Path, tmp_path: Path, capsys, args: list[str], message: str,
) -> None:
    out_dir = tmp_path / "never"
    code, _, err = run(["export", str(climb_plan_dir), "--out", str(out_dir), *args], capsys)
    assert code == 2 and message in err and err.count("\n") == 1
    assert not out_dir.exists()


def test_export_of_a_missing_folder_or_a_plan_without_positions(
    climb_plan_dir: Path, tmp_path: Path, capsys,
) -> None:
    code, _, err = run(["export", str(tmp_path / "nope")], capsys)
    assert code == 2 and "does not exist" in err
    bare = tmp_path / "bare"
    bare.mkdir()
    table = pd.read_csv(climb_plan_dir / "plan.csv").drop(columns=["lat_deg", "lon_deg"])
    table.to_csv(bare / "plan.csv", index=False)
    code, _, err = run(["export", str(bare), "-f", "gpx"], capsys)
    assert code == 2 and "needs positions" in err
    assert sorted(p.name for p in bare.iterdir()) == ["plan.csv"]  # nothing written
    code, _, _ = run(["export", str(bare), "-f", "fit-workout,zwo", "-q"], capsys)
    assert code == 0  # no map needed for those


def test_optimize_export_of_a_route_without_positions_is_refused_before_work(
    tmp_path: Path, capsys,
) -> None:
    route = tmp_path / "flat.csv"
    route.write_text("distance_m,elevation_m\n0,10\n1000,12\n2000,11\n")
    out_dir = tmp_path / "o"
    code, _, err = run(["optimize", str(route), "--out", str(out_dir), "--export", "gpx"],
                       capsys)
    assert code == 2 and "needs positions" in err
    assert not out_dir.exists()


@pytest.mark.slow  # optimize and simulate as subprocesses: about 6 s
def test_simulate_refuses_to_replace_the_plan_it_rides(climb_plan_dir: Path, tmp_path: Path,
                                                       capsys,
                                                       short_climb_csv: Path) -> None:
    plan_dir = tmp_path / "out"
    shutil.copytree(climb_plan_dir, plan_dir)
    before = (plan_dir / "plan.csv").read_bytes()
    code, _, err = run(["simulate", "mt-tam-climb", "--strategy", "plan", "--plan",
                        str(plan_dir), "--out", str(plan_dir)], capsys)
    assert code == 2 and "--force" in err
    code, _, err = run(["simulate", "mt-tam-climb", "--strategy", "even", "--out",
                        str(plan_dir)], capsys)
    assert code == 2 and "another kind" in err and "'nlp'" in err
    assert (plan_dir / "plan.csv").read_bytes() == before
    ride = tmp_path / "ride"
    code, _, _ = run(["simulate", "mt-tam-climb", "--strategy", "plan", "--plan",
                      str(plan_dir), "--out", str(ride)], capsys)
    assert code == 0
    assert json.loads((ride / "summary.json").read_text())["method"].startswith("sim:")
    # the same kind may be replaced; another kind only with --force
    code, _, _ = run(["simulate", "mt-tam-climb", "--strategy", "even", "--out", str(ride)],
                     capsys)
    assert code == 0
    code, _, _ = run(["optimize", str(short_climb_csv), "--dx", "500", "--out", str(ride),
                      "--force"], capsys)
    assert code == 0
    assert json.loads((ride / "summary.json").read_text())["method"] == "nlp"


def test_version_and_short_help(capsys) -> None:
    code, out, _ = run(["--version"], capsys)
    assert code == 0 and out.startswith("ebike-ocp ") and "IPOPT" in out
    for args in (["-h"], ["export", "-h"], ["optimize", "-h"], ["route", "-h"]):
        code, out, _ = run(args, capsys)
        assert code == 0 and "Usage" in out, args


@pytest.mark.parametrize("start", ["2027-02-30T07:30", "7.30", "2027-05-10T07:30 PDT"])
def test_bad_start_is_refused_before_any_work(tmp_path: Path, capsys,
                                              start: str) -> None:
    code, _, err = run(["optimize", "mt-tam-climb", "--start", start, "--out",
                        str(tmp_path / "o")], capsys)
    assert code == 2 and "--start" in err and not (tmp_path / "o").exists()
    assert "Traceback" not in err


def test_export_refuses_a_local_start_on_a_plan_without_positions(tmp_path: Path,
                                                                   capsys) -> None:
    """A plan without positions has no time zone: `export --start 07:30` (or a dated local
    time) is refused as `optimize --start 07:30` is (one line, exit 2, nothing written), not
    read in UTC; an explicit offset is taken."""
    route = tmp_path / "nopos.csv"
    route.write_text("distance_m,elevation_m\n0,100\n1000,120\n2000,150\n3000,140\n")
    plan = tmp_path / "plan"
    assert run(["optimize", str(route), "--out", str(plan), "-q"], capsys)[0] == 0
    refusals = []
    for start in ("07:30", "2027-05-10T07:30"):
        code, out, err = run(["export", str(plan), "--start", start, "-f", "zwo", "-q",
                              "--out", str(tmp_path / "e")], capsys)
        assert code == 2 and not (tmp_path / "e").exists(), (start, out, err)
        assert len(err.strip().splitlines()) == 1 and "give the UTC offset" in err
        assert "Traceback" not in err
        refusals.append(err.replace(start, "START"))
    code, _, opt_err = run(["optimize", str(route), "--start", "07:30", "--out",
                            str(tmp_path / "o"), "-q"], capsys)
    assert code == 2 and opt_err.replace("07:30", "START") == refusals[0]  # the one rule
    code, out, _ = run(["export", str(plan), "--start", "2027-05-10T07:30Z", "-f", "zwo",
                        "--out", str(tmp_path / "e")], capsys)
    assert code == 0 and "start Mon 2027-05-10 07:30 (UTC+00:00)" in out


@pytest.mark.parametrize(("start", "message"), [
    ("2027-11-07T01:30", "happens twice in America/Los_Angeles"),
    ("2027-03-14T02:30", "does not exist in America/Los_Angeles")])
def test_a_local_time_the_clocks_skip_or_repeat_is_refused(
        climb_plan_dir: Path, tmp_path: Path, capsys, start: str, message: str) -> None:
    """optimize and export refuse a start at the fall-back's repeated hour (as the spring
    gap's): one line, exit 2, nothing written."""
    for args in (["optimize", "mt-tam-climb"], ["export", str(climb_plan_dir), "-f", "zwo"]):
        code, _, err = run([*args, "--start", start, "-q", "--out", str(tmp_path / "o")],
                           capsys)
        assert code == 2 and message in err and not (tmp_path / "o").exists(), (args, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_dated_start_in_the_routes_zone_in_the_summary(climb_plan_dir: Path) -> None:
    """`optimize mt-tam-climb --start 07:30`: today at 07:30 in California, the finish the
    travel time later, sunrise before sunset on that date, all with the zone's offset."""
    s = json.loads((climb_plan_dir / "summary.json").read_text())
    start, finish = (dt.datetime.fromisoformat(s[k]) for k in ("start_time", "finish_time"))
    assert s["time_zone"] == "America/Los_Angeles" and start.strftime("%H:%M") == "07:30"
    assert start.utcoffset() in (dt.timedelta(hours=-7), dt.timedelta(hours=-8))
    assert (finish - start).total_seconds() == pytest.approx(s["travel_time_s"], abs=0.5)
    rise, sunset = (dt.datetime.fromisoformat(s[k]) for k in ("sunrise", "sunset"))
    assert rise.date() == sunset.date() == start.date() and rise < sunset
    assert rise.utcoffset() == start.utcoffset()


def test_a_december_afternoon_start_is_flagged_for_sunset(
        climb_plan_dir: Path, tmp_path: Path, capsys) -> None:
    """The climb (about 30 min) started at 16:40 on 2026-12-21, sunset 16:54 there: the cue
    sheet warns and names the section where the plan passes sunset; at 12:00 no warning."""
    plan_dir = tmp_path / "plan"
    shutil.copytree(climb_plan_dir, plan_dir)
    code, _, _ = run(["export", str(plan_dir), "--format", "page",
                        "--start", "2026-12-21T16:40"], capsys)
    assert code == 0
    md = (plan_dir / "cues.md").read_text()
    assert "darkness begins in section" in md and "after sunset (16:54)" in md
    assert "darkness begins in section" in (plan_dir / "plan.html").read_text()
    index = int(md.split("darkness begins in section ")[1].split()[0])
    cues = pd.read_csv(plan_dir / "cues.csv")
    clock = dict(zip(cues["section"], cues["clock"], strict=True))
    # the section ends after sunset, the one before it before sunset
    assert clock[index] > "16:54:28" and (index == 1 or clock[index - 1] <= "16:54:28")
    code, _, _ = run(["export", str(plan_dir), "--format", "page",
                      "--start", "2026-12-21T12:00"], capsys)
    assert code == 0 and "dark" not in (plan_dir / "cues.md").read_text().lower()


@pytest.mark.parametrize("start", ["2027-05-10T07:30+02:00", "2027-05-10T07:30Z"])
def test_a_start_in_another_offset_is_one_warning_in_the_routes_zone(
        climb_plan_dir: Path, tmp_path: Path, capsys, start: str) -> None:
    """07:30+02:00 (or Z) in California is the evening (or night) before there: cues.md says
    once that the whole ride is in the dark, with Pacific clock times, not "ends before
    sunrise (15:05)" and "ends 29 min after sunset (05:08)" together."""
    code, _, _ = run(["export", str(climb_plan_dir), "--start", start, "-f", "gpx", "-q",
                      "--out", str(tmp_path / "e")], capsys)
    assert code == 0
    md = (tmp_path / "e" / "cues.md").read_text()
    dark = [line for line in md.splitlines() if "dark:" in line]
    assert len(dark) == 1 and "the whole ride is in the dark" in dark[0], dark
    assert "after sunset (20:08 America/Los_Angeles)" in dark[0]
    assert "15:05" not in md and "05:08" not in md


def test_exports_beside_a_plan_do_not_outlive_it(tmp_path: Path, capsys,
                                                short_climb_csv: Path) -> None:
    """`export PLAN_DIR` lists its files in the folder's result set: a new plan written there
    replaces them with the rest, so no cue sheet of an old plan is left beside a new one."""
    out_dir = tmp_path / "out"
    route = str(short_climb_csv)
    assert run(["optimize", route, "--dx", "500", "--out", str(out_dir)], capsys)[0] == 0
    assert run(["export", str(out_dir), "-q", "-f", "gpx"], capsys)[0] == 0
    assert (out_dir / "cues.csv").is_file() and (out_dir / "plan.gpx").is_file()
    assert run(["optimize", route, "--dx", "250", "--out", str(out_dir)], capsys)[0] == 0
    assert not (out_dir / "cues.csv").exists() and not (out_dir / "plan.gpx").exists()
    assert (out_dir / "plan.csv").is_file() and (out_dir / "track.csv").is_file()
    # with --export the exports are part of the plan's own set
    assert run(["optimize", route, "--dx", "250", "--out", str(out_dir), "--export",
                "zwo"], capsys)[0] == 0
    assert (out_dir / "plan.zwo").is_file() and (out_dir / "cues.md").is_file()
