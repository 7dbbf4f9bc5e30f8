"""The command line: outputs, exit codes and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.plan.plan import PLAN_COLUMNS, POSITION_COLUMNS

SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "routes"


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_optimize_writes_plan_summary_and_figure(tmp_path: Path, capsys,
                                                 short_climb_csv: Path) -> None:
    out_dir = tmp_path / "out"
    code, out, _ = run(["optimize", str(short_climb_csv), "--dx", "250", "--out", str(out_dir)],
                       capsys)
    assert code == 0
    assert "status locally optimal" in out
    table = pd.read_csv(out_dir / "plan.csv")
    # motor_temp_c: the motor's heat evaluated on the plan (ebike_ocp.metrics.motor_heat, issue 23)
    assert list(table.columns) == [*PLAN_COLUMNS, "motor_temp_c", *POSITION_COLUMNS]
    summary = json.loads((out_dir / "summary.json").read_text())
    for key in (
        "travel_time_s", "status", "solver_status", "iterations", "build_time_s", "solve_time_s",
        "final_soc", "max_sof", "distance_m", "climbing_m", "params",
        # a coach's figures and the motor's heat (issue 23)
        "np_w", "intensity_factor", "tss", "variability_index", "rider_work_kj",
        "motor_temp_max_c", "motor_temp_limit_c",
    ):
        assert key in summary
    assert summary["params"]["battery"]["capacity_ah"] == 9.6
    assert (out_dir / "plan.png").stat().st_size > 10_000
    assert not list(out_dir.glob(".*tmp"))  # no temporary files left


def test_route_info_json(capsys) -> None:
    code, out, _ = run(["route", "info", "mt-tam-climb", "--json"], capsys)
    assert code == 0
    info = json.loads(out)
    assert info["distance_m"] == pytest.approx(20_000, rel=0.01)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["optimize", "no/such/file.gpx"], "no/such/file.gpx"),
        (["optimize", "mt-tam-climb", "--dx", "-5"], "--dx"),
        (["optimize", "mt-tam-climb", "--soc-final", "2"], "--soc-final"),
        (["optimize", "mt-tam-climb", "--soc", "1.5"], "--soc must lie in [0, 1]"),
        (["route", "info", "nonexistent-route-name"], "nonexistent-route-name"),
    ],
)
def test_bad_input_is_one_line_exit_2_nothing_written(
    tmp_path: Path, capsys, args: list[str], fragment: str
) -> None:
    out_dir = tmp_path / "out"
    code, _, err = run([*args, "--out", str(out_dir)] if args[0] == "optimize" else args, capsys)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1
    assert fragment in err
    assert not out_dir.exists()


@pytest.mark.parametrize(
    "name",
    ["e_gpx_mismatched_close_tag.gpx", "e_gpx_no_elevations.gpx", "e_gpx_waypoints_only.gpx",
     "e_fit_unexpected_eof.fit"],
)
def test_broken_shared_files_are_refused(tmp_path: Path, capsys, name: str) -> None:
    if not SHARED.is_dir():
        pytest.skip("shared routes not available")
    code, _, err = run(["optimize", str(SHARED / name), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_invalid_parameter_file_is_exit_2(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "p.toml"
    bad.write_text("[battery]\ncapacity_ah = 0\n")
    code, _, err = run(
        ["optimize", "mt-tam-climb", "--params", str(bad), "--out", str(tmp_path / "o")], capsys
    )
    assert code == 2
    assert "battery.capacity_ah" in err and "0" in err


def test_csv_with_nan_is_exit_2(tmp_path: Path, capsys) -> None:
    f = tmp_path / "r.csv"
    f.write_text("distance_m,elevation_m\n0,10\n100,nan\n200,12\n")
    code, _, err = run(["optimize", str(f), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and err.count("\n") == 1


def test_infeasible_final_soc_is_exit_3(tmp_path: Path, capsys) -> None:
    route = tmp_path / "flat.csv"
    route.write_text("distance_m,elevation_m\n0,0\n500,0\n1000,0\n")
    params = tmp_path / "p.toml"
    params.write_text("[initial]\nsoc = 0.4\n")
    code, _, err = run(
        ["optimize", str(route), "--params", str(params), "--soc-final", "1.0", "--dx", "100",
         "--out", str(tmp_path / "o")],
        capsys,
    )
    assert code == 3
    assert "SOC >= 1" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_installed_console_script_prints_no_traceback(tmp_path: Path) -> None:
    proc = subprocess.run(
        [*_console_script(), "optimize", str(tmp_path / "missing.gpx")],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0


def _console_script() -> list[str]:
    """The installed ``ebike-ocp`` beside this interpreter, else ``python -m ebike_ocp``."""
    script = Path(sys.executable).with_name("ebike-ocp")
    return [str(script)] if script.exists() else [sys.executable, "-m", "ebike_ocp"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [(["optimize", "--dx", "abc"], "--dx"), (["optimize", "--bogus"], "--bogus"),
     (["no-such-command"], "no-such-command")],
)
def test_usage_errors_are_one_line_exit_2(capsys, args: list[str], fragment: str) -> None:
    code, _, err = run(args, capsys)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err


def test_followable_limits_the_plans_steps_and_a_params_file_wins(
        tmp_path: Path, capsys, short_climb_csv: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--followable: the limits of a plan a rider can follow (issue 23, item 5), in every
    riding command's options; a --params file's own limit is kept."""
    out = tmp_path / "followable"
    code, text, _ = run(["optimize", str(short_climb_csv), "--dx", "250", "--followable",
                         "--out", str(out)], capsys)
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["params"]["limits"]["rider_step_max_w"] == 50.0
    assert s["params"]["limits"]["climb_min_power_w"] == 50.0
    steps = s["rider_power_steps"]
    assert steps["limited"] and steps["jumps_over_step"] == 0
    assert steps["zero_rows_on_climbs"] == 0
    assert "rider power: 0 jumps over 50 W" in text and "not limited" not in text
    own = tmp_path / "own.toml"
    own.write_text("[limits]\nrider_step_max_w = 80.0\n")
    out2 = tmp_path / "own"
    code, _, _ = run(["optimize", str(short_climb_csv), "--dx", "250", "--followable",
                      "--params", str(own), "--out", str(out2)], capsys)
    assert code == 0
    lim = json.loads((out2 / "summary.json").read_text())["params"]["limits"]
    assert (lim["rider_step_max_w"], lim["climb_min_power_w"]) == (80.0, 50.0)
    monkeypatch.setenv("COLUMNS", "200")  # the help's table whole, in the test's process
    for cmd in ("dp", "mpc", "simulate", "compare", "validate"):
        code, text, _ = run([cmd, "--help"], capsys)
        assert code == 0 and "--followable" in text, cmd
