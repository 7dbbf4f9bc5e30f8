"""``ebike-ocp mpc`` end to end on the 20 km climb."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.plan.plan import PLAN_COLUMNS


def test_mpc_command_writes_trace_summary_and_figures(tmp_path) -> None:
    out = tmp_path / "mpc"
    rc = main(["mpc", "mt-tam-climb", "--scenario", "battery-aged", "--dx", "250",
               "--dt", "1.0", "--out", str(out)])
    assert rc == 0
    for name in ("plan.csv", "summary.json", "replans.csv", "mpc.png", "replan_times.png"):
        assert (out / name).is_file(), name
    trace = pd.read_csv(out / "plan.csv")
    assert set(PLAN_COLUMNS) <= set(trace.columns)
    assert {"planned_v_mps", "planned_soc", "first_plan_v_mps", "sof_estimate"} <= set(
        trace.columns)
    s = json.loads((out / "summary.json").read_text())
    for key in ("travel_time_s", "replans", "replan_time_median_s", "replan_time_p95_s",
                "replan_time_max_s", "fallbacks", "replan_failures", "breaches", "scenario"):
        assert key in s, key
    assert s["scenario"]["capacity_factor"] == 0.8
    assert s["breaches"]["battery_empty_time_s"] == 0.0
    # one ride, one work figure: the intensity figures on the simulator's steps (the rows
    # missed the step account by 0.7 %)
    assert s["rider_work_kj"] == pytest.approx(3.6 * s["rider_work_wh"], rel=1e-3)
    assert s["intensity"]["record"] == "the method's own time steps"
    # the ride's positions, as a plan's: `export` (and `review`) take an MPC ride's folder
    assert {"lat_deg", "lon_deg"} <= set(trace.columns) and (out / "track.csv").is_file()
    assert main(["export", str(out), "--format", "gpx"]) == 0
    assert (out / "plan.gpx").stat().st_size > 1000


@pytest.mark.slow  # the MPC's closed loop and the compare report on the climb, about 5 s
def test_mpc_compare_writes_table_and_report(tmp_path) -> None:
    out = tmp_path / "cmp"
    rc = main(["mpc", "mt-tam-climb", "--scenario", "rider-strong", "--dx", "250", "--dt", "1.0",
               "--compare", "--no-dp", "--out", str(out)])
    assert rc == 0
    df = pd.read_csv(out / "comparison.csv")
    assert list(df["strategy"]) == ["open-loop", "mpc", "aggressive", "conservative"]
    assert {"travel_time_s", "rider_overask_steps", "battery_empty_time_s"} <= set(df.columns)
    md = (out / "comparison.md").read_text()
    assert "rider-strong" in md and "MPC" in md
    # the MPC ride's positions and the route's track, as without --compare (export reads them)
    assert (out / "track.csv").is_file()
    assert {"lat_deg", "lon_deg"} <= set(pd.read_csv(out / "plan.csv").columns)


def test_mpc_command_rejects_bad_scenario(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[battery]\ncapacity_factor = 7\n")
    assert main(["mpc", "mt-tam-climb", "--scenario", str(bad), "--out", str(tmp_path)]) == 2
    assert "battery.capacity_factor" in capsys.readouterr().err
    assert main(["mpc", "mt-tam-climb", "--scenario", "nope", "--out", str(tmp_path)]) == 2



def test_mpc_bad_budget_names_the_option(tmp_path, capsys) -> None:
    out = tmp_path / "o"
    assert main(["mpc", "mt-tam-climb", "--budget", "-1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--budget" in err[0] and "-1" in err[0]
    assert not out.exists()
