"""``--wind FILE`` on the command line: refused without --start or when it misses the ride
(exit 2, nothing written); the simulator rides it and plan.csv shows the headwind met."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.day.forecast import HEIGHT_FACTOR

from .test_forecast import open_meteo


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(("extra", "why"), [
    ([], "--wind needs --start"),
    (["--start", "2027-05-10T12:30"], "the ride starting 2027-05-10 12:30: it does not cover"),
])
def test_wind_missing_the_ride_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                          extra: list[str], why: str) -> None:
    wind = open_meteo(tmp_path / "w.json", range(6, 12), [20.0] * 6, [0.0] * 6)
    code, _, err = run(["simulate", "mt-tam-climb", "--strategy", "aggressive", "--wind",
                        str(wind), "--out", str(tmp_path / "o"), *extra], capsys)
    assert code == 2 and why in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_far_forecast_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wind = open_meteo(tmp_path / "w.json", range(6, 12), [20.0] * 6, [0.0] * 6, lat=39.0)
    code, _, err = run(["optimize", "mt-tam-climb", "--start", "2027-05-10T07:30", "--wind",
                        str(wind), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "does not cover the ride's place" in err
    assert not (tmp_path / "o").exists()


def test_simulator_rides_a_wind_that_turns(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """36 km/h from the west until 08:00, from the north from 08:15: plan.csv's headwind is
    that wind against the road's bearing at each row's time; the summary says how the
    fixed point went."""
    wind = open_meteo(tmp_path / "w.json", range(6, 12), [36.0] * 6, [270.0] * 6)
    obj = json.loads(wind.read_text())
    obj["hourly"]["time"] = [f"2027-05-10T{h:02d}:{m:02d}" for h, m in
                             ((6, 0), (7, 0), (8, 0), (8, 15), (9, 0), (10, 0))]
    obj["hourly"]["wind_direction_10m"] = [270.0, 270.0, 270.0, 0.0, 0.0, 0.0]
    wind.write_text(json.dumps(obj))
    out = tmp_path / "o"
    code, text, err = run(["simulate", "mt-tam-climb", "--strategy", "aggressive", "--start",
                           "2027-05-10T07:45", "--wind", str(wind), "--out", str(out)], capsys)
    assert code == 0, err
    assert "wind: w.json" in text
    t = pd.read_csv(out / "plan.csv")
    s = json.loads((out / "summary.json").read_text())
    info = s["wind_forecast"]
    assert info["converged"] and info["rounds"][-1]["max_time_change_s"] < 30.0
    speed = 10.0 * HEIGHT_FACTOR
    time_s, from_deg = t["time_s"].to_numpy(), t["wind_from_deg"].to_numpy()
    early, late = time_s < 10 * 60, time_s > 35 * 60
    assert early.any() and late.any()
    assert np.cos(np.radians(from_deg[early] - 270.0)) == pytest.approx(1.0, abs=1e-6)
    assert np.cos(np.radians(from_deg[late])) == pytest.approx(1.0, abs=1e-6)
    assert t["wind_speed_mps"].to_numpy()[early] == pytest.approx(speed)
    # the headwind is the wind against the road's bearing (a segment mean, so a curvy road
    # departs from the point value a little)
    point = (t["wind_speed_mps"] * np.cos(np.radians(t["wind_from_deg"] - t["heading_deg"]))
             ).to_numpy()
    segment = 0.5 * (point[:-1] + point[1:])  # the row's segment, to the next row
    headwind = t["headwind_mps"].to_numpy()[:-1]
    assert np.corrcoef(segment, headwind)[0, 1] > 0.95
    assert np.median(np.abs(segment - headwind)) < 0.3


def test_mpc_takes_the_forecast_but_not_yet_with_compare(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wind = open_meteo(tmp_path / "w.json", range(6, 12), [20.0] * 6, [0.0] * 6)
    code, _, err = run(["mpc", "mt-tam-climb", "--compare", "--start", "2027-05-10T07:30",
                        "--wind", str(wind), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "--compare" in err and not (tmp_path / "o").exists()


def test_the_printed_mean_headwind_weighs_each_row_by_its_interval() -> None:
    """Rows dense where the mesh was refined must not weigh more: 9 short rows of +8 m/s over
    90 m and one row of -8 m/s over 910 m ride mostly against -8 m/s (a plain mean of the rows
    said +6.4 m/s); the time weights (the short rows at 4 m/s, the long one at 10 m/s) too."""
    from ebike_ocp.cli.ride_day import wind_lines
    from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan

    x = np.r_[np.arange(10) * 10.0, 1000.0]
    t = np.r_[np.arange(10) * 2.5, 22.5 + 91.0]
    hw = np.r_[np.full(9, 8.0), -8.0, -8.0]
    table = pd.DataFrame({c: np.zeros(x.size) for c in PLAN_COLUMNS})
    table["distance_m"], table["time_s"], table["headwind_mps"] = x, t, hw
    info = {"source": "a test", "height_factor": 0.6, "times": "the plan's",
            "rounds": [{"max_time_change_s": 0.0}], "converged": True}
    line = wind_lines(Plan(table, {"wind_forecast": info}))[1]
    by_km = (90 * 8.0 - 910 * 8.0) / 1000 * 3.6
    by_h = (22.5 * 8.0 - 91.0 * 8.0) / 113.5 * 3.6
    assert f"mean {by_km:+.1f} km/h over the distance, {by_h:+.1f} km/h over the time" in line
