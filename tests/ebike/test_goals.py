"""Ride goals: target time (least rider work), effort bound, and the infeasible target, on the
first 5 km of the bundled climb (the century's are the slow tests' of tests/ebike/test_century)."""

from __future__ import annotations

import json

import pytest

from ebike_ocp.checks.reintegration import integrate_plan
from ebike_ocp.cli import main
from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import RideGoal, parse_duration, rider_work_j
from ebike_ocp.support.durations import format_duration

EU = with_ebike(Params(), "eu-pedelec")
CP = load_rider("trained-amateur").apply(Params())  # the default rider of every command


@pytest.fixture(scope="module")
def fastest(short_climb):
    return solve_goal(short_climb, EU, OcpSettings(), RideGoal()).plan


def test_target_time_ten_percent_slower_meets_it_with_less_work(short_climb, fastest) -> None:
    target = 1.1 * fastest.travel_time_s
    plan = solve_goal(short_climb, EU, OcpSettings(),
                      RideGoal("target-time", target_time_s=target)).plan
    assert plan.converged
    assert abs(plan.travel_time_s / target - 1.0) < 0.005
    assert rider_work_j(plan.table) < 0.95 * rider_work_j(fastest.table)
    s = plan.summary
    assert s["goal"]["kind"] == "target-time" and s["goal"]["target_time_s"] == target
    assert s["fastest_time_s"] == pytest.approx(fastest.travel_time_s)
    # effort as defined: the work the summary reports is the table's
    assert s["rider_work_wh"] == pytest.approx(rider_work_j(plan.table) / 3600.0)


def test_target_time_plan_fatigue_is_the_riders(short_climb) -> None:
    """The least-work plan's SOF is the fatigue its own power gives (the critical-power rider,
    whose W' balance runs on a lifted excess power e >= P - P_c): ridden again from each row's
    state under the row's controls (checks.reintegration), every row ends on the next row's
    SOF. Under the work objective the excess once floated above its bound where the SOF did
    not bind: on mt-tam-climb in 36 min the plan's SOF was 0.67 at the finish, 0.05 ridden.
    (On the paper's bike: a held row's assist is what the NLP delivers, no cut-off's fade.)"""
    fastest = solve_goal(short_climb, CP, OcpSettings(), RideGoal()).plan
    result = solve_goal(short_climb, CP, OcpSettings(),
                        RideGoal("target-time", target_time_s=1.1 * fastest.travel_time_s))
    check = integrate_plan(result.plan, CP, road=result.mesh.road(), restart=True)
    assert check.max_abs_sof_error < 2e-3


def test_target_time_faster_than_possible_names_the_fastest(short_climb, fastest) -> None:
    target = 0.9 * fastest.travel_time_s
    with pytest.raises(InfeasibleError) as info:
        solve_goal(short_climb, EU, OcpSettings(), RideGoal("target-time", target_time_s=target))
    assert format_duration(fastest.travel_time_s) in str(info.value)
    assert "faster than the fastest possible ride" in str(info.value)


def test_effort_bound_holds_and_costs_time(short_climb, fastest) -> None:
    assert fastest.summary["max_sof"] > 0.6  # the bound below binds
    plan = solve_goal(short_climb, EU, OcpSettings(), RideGoal("effort", effort=0.5)).plan
    assert plan.table["sof"].max() <= 0.5 + 1e-6
    assert plan.travel_time_s > fastest.travel_time_s
    assert plan.summary["goal"]["kind"] == "effort"


def test_soc_final_with_target_time(short_climb, fastest) -> None:
    goal = RideGoal("target-time", target_time_s=1.1 * fastest.travel_time_s, soc_final=0.9)
    plan = solve_goal(short_climb, EU, OcpSettings(), goal).plan
    assert plan.table["soc"].iloc[-1] >= 0.9 - 1e-6


@pytest.mark.parametrize("text", ["4:30", "4:60:00", "-1:00:00", "abc", "0:00:00", ""])
def test_bad_durations(text: str) -> None:
    with pytest.raises(InputError, match=r"goal\.target_time_s"):
        parse_duration(text)


def test_goal_options_validated() -> None:
    assert parse_duration("3:05:09") == 3 * 3600 + 5 * 60 + 9
    with pytest.raises(InputError, match="not both"):
        RideGoal.from_options("3:00:00", 0.5, None)
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(InputError, match=r"goal\.effort"):
            RideGoal.from_options(None, bad, None)


def test_cli_goal_exit_codes_and_outputs(tmp_path, capsys, fastest, short_climb_csv) -> None:
    out = tmp_path / "o"
    fast = format_duration(0.9 * fastest.travel_time_s)
    rc = main(["optimize", str(short_climb_csv), "--ebike", "eu-pedelec", "--rider", "paper",
               "--target-time", fast, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 3 and format_duration(fastest.travel_time_s) in err
    assert not out.exists()
    rc = main(["optimize", str(short_climb_csv), "--ebike", "eu-pedelec", "--effort", "0.6",
               "--out", str(out)])
    lines = capsys.readouterr().out.splitlines()
    assert rc == 0
    assert lines[0].startswith("bike eu-pedelec:") and lines[1].startswith("goal fastest ride")
    s = json.loads((out / "summary.json").read_text())
    assert s["ebike"]["name"] == "eu-pedelec" and s["goal"]["kind"] == "effort"
    assert "assist_mode" in (out / "plan.csv").read_text().splitlines()[0]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--ebike", "moped"], "unknown e-bike class 'moped'"),
        (["--ebike", "eu-pedelec", "--assist-mode", "boost"], "motor.assist_mode 'boost'"),
        (["--target-time", "3h"], "--target-time must be H:MM:SS"),
        (["--effort", "2"], "--effort must lie in (0, 1]"),
    ],
)
def test_cli_bad_input_exit_2(tmp_path, capsys, args, fragment, short_climb_csv) -> None:
    out = tmp_path / "o"
    rc = main(["optimize", str(short_climb_csv), *args, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and fragment in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("command", [["dp"], ["simulate", "--strategy", "conservative"]])
def test_every_riding_command_names_the_bike_first(
    tmp_path, capsys, command, short_climb_csv
) -> None:
    out = tmp_path / "o"
    rc = main([*command, str(short_climb_csv), "--ebike", "eu-pedelec", "--out", str(out)])
    lines = capsys.readouterr().out.splitlines()
    assert rc == 0 and lines[0].startswith("bike eu-pedelec: assist to 25 km/h")
    assert lines[1].startswith("goal ") and lines[2].startswith("rider: ")
    s = json.loads((out / "summary.json").read_text())
    assert s["ebike"]["name"] == "eu-pedelec"
    assert s["goal"]["description"] == lines[1]


def test_simulate_names_the_goal_of_the_plan_it_rides(
    tmp_path, capsys, fastest, short_climb_csv
) -> None:
    plan_dir = tmp_path / "plan"
    fastest.write(plan_dir)
    out = tmp_path / "o"
    rc = main(["simulate", str(short_climb_csv), "--ebike", "eu-pedelec", "--rider", "paper",
               "--strategy", "plan", "--plan", str(plan_dir), "--out", str(out)])
    lines = capsys.readouterr().out.splitlines()
    assert rc == 0 and lines[0].startswith("bike eu-pedelec")
    assert lines[1] == "goal ride the plan (its goal: fastest ride)"
    s = json.loads((out / "summary.json").read_text())
    assert s["goal"]["kind"] == "strategy" and s["goal"]["plan_goal"]["kind"] == "fastest"
