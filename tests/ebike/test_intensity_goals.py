"""Goals a coach sets (issue 23, item 3): --target-if and --target-tss bound the plan's NP
through its 4th-power mean, --easy-start caps the first minutes; they combine with the fastest
ride and with --target-time; every plan's summary.json carries NP, IF, TSS, VI and work. The
figures are computed again here on the 1-s grid, independently of the NLP."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.metrics.intensity import intensity
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params
from ebike_ocp.params.ebike import with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import IntensityGoal, RideGoal, parse_duration
from ebike_ocp.routes import load_route

CP = load_rider("trained-amateur").apply(Params())
FTP = CP.rider.cp_w  # CP = 1.00 x FTP
FAST = OcpSettings(dx_m=250.0, refine_rounds=0, measure_secondary_cost=False)


def _figures(plan) -> dict[str, float]:
    t = plan.table["time_s"].to_numpy()
    return intensity(t, plan.table["p_rider_w"].to_numpy(), FTP)


@pytest.fixture(scope="module")
def plans(short_climb):
    fastest = solve_goal(short_climb, CP, FAST, RideGoal())
    f = _figures(fastest.plan)
    caps = IntensityGoal(if_max=round(0.85 * f["intensity_factor"], 3))
    bounded = solve_goal(short_climb, CP, FAST, RideGoal(intensity=caps))
    tss = IntensityGoal(tss_max=round(0.8 * f["tss"], 2))
    by_tss = solve_goal(short_climb, CP, FAST, RideGoal(intensity=tss))
    return fastest, (caps, bounded), (tss, by_tss)


def test_target_if_holds_np_and_slows_the_ride(plans) -> None:
    fastest, (caps, bounded), _ = plans
    f = _figures(bounded.plan)
    assert f["intensity_factor"] <= caps.if_max * (1 + 1e-4)
    assert f["intensity_factor"] >= caps.if_max * 0.97  # binding: not far below
    assert bounded.plan.travel_time_s > fastest.plan.travel_time_s
    rep = bounded.plan.summary["intensity_goal"]
    assert rep["ok"] and rep["binding"] and rep["np_w"] <= rep["np_bound_w"] * (1 + 1e-9)


def test_the_bound_is_calibrated_where_rider_power_changes_within_30_s(short_climb) -> None:
    # the EU pedelec's rider power changes between rows: NP's 4th-power bound is ~6 % loose,
    # and the calibration passes bring the plan's IF to within 1 % under its target
    eu = with_ebike(CP, "eu-pedelec")
    fastest = solve_goal(short_climb, eu, FAST, RideGoal()).plan
    x = round(0.85 * _figures(fastest)["intensity_factor"], 3)
    plan = solve_goal(short_climb, eu, FAST, RideGoal(intensity=IntensityGoal(if_max=x))).plan
    rep = plan.summary["intensity_goal"]
    assert rep["np_bound_w"] > 1.03 * rep["np_w"]  # the gap is there ...
    assert 0.99 * x <= _figures(plan)["intensity_factor"] <= x * (1 + 1e-4)  # ... and closed
    assert plan.summary["intensity_calibrations"] >= 1


def test_target_tss_holds(plans) -> None:
    fastest, _, (tss, by_tss) = plans
    f = _figures(by_tss.plan)
    assert f["tss"] <= tss.tss_max * (1 + 1e-4)
    assert by_tss.plan.travel_time_s > fastest.plan.travel_time_s


def test_easy_start_with_a_target_time(short_climb) -> None:
    fastest = solve_goal(short_climb, CP, FAST, RideGoal()).plan
    target = 1.15 * fastest.travel_time_s
    caps = IntensityGoal(easy_start_s=300.0, easy_start_share=0.6)
    goal = RideGoal("target-time", target_time_s=target, intensity=caps)
    plan = solve_goal(short_climb, CP, FAST, goal).plan
    t, p = plan.table["time_s"].to_numpy(), plan.table["p_rider_w"].to_numpy()
    assert plan.travel_time_s <= target * (1 + 1e-6)
    assert p[:-1][t[:-1] < 300.0].max() <= 0.6 * FTP * (1 + 1e-4) + 1e-3
    assert plan.summary["intensity_goal"]["ok"]


@pytest.mark.slow  # three bounded NLPs: about 5 s
def test_a_target_time_too_fast_for_the_bounds_names_the_fastest_within_them(
        plans, short_climb) -> None:
    fastest, (caps, bounded), _ = plans
    t_f, t_caps = fastest.plan.travel_time_s, bounded.plan.travel_time_s
    goal = RideGoal("target-time", target_time_s=t_f + 0.3 * (t_caps - t_f), intensity=caps)
    with pytest.raises(InfeasibleError, match="the fastest ride within them takes"):
        solve_goal(short_climb, CP, FAST, goal)


def test_bad_intensity_options_exit_2(tmp_path, capsys) -> None:
    for args in (["--target-if", "0"], ["--target-tss", "-5"], ["--easy-start", "45"],
                 ["--easy-start-share", "0.5"], ["--effort", "0.8", "--target-if", "0.7"]):
        assert main(["optimize", "mt-tam-climb", *args, "--out", str(tmp_path / "o")]) == 2
        assert capsys.readouterr().err.count("\n") == 1
        assert not (tmp_path / "o" / "summary.json").exists()
    assert parse_duration("0:45", option="--easy-start", short=True) == 2700.0
    with pytest.raises(InputError, match="--easy-start"):
        parse_duration("45", option="--easy-start", short=True)


@pytest.mark.slow  # optimize refines its mesh, then solves the bounded ride on it
def test_cli_target_if_writes_np_if_tss(tmp_path, capsys, short_climb_csv) -> None:
    out = tmp_path / "o"
    assert main(["optimize", str(short_climb_csv), "--target-if", "0.75", "--out",
                 str(out)]) == 0
    text = capsys.readouterr().out
    assert "intensity goal" in text and "kept" in text
    s = json.loads((out / "summary.json").read_text())
    for key in ("np_w", "intensity_factor", "tss", "variability_index", "rider_work_kj"):
        assert np.isfinite(s[key])
    assert s["intensity_factor"] <= 0.75 * (1 + 1e-4)
    assert s["goal"]["intensity"]["if_max"] == 0.75


def test_a_flat_short_route_keeps_the_bound_its_rows_were_calibrated_past(tmp_path) -> None:
    """On 5 km of flat road the NLP's NP bound (all of S over T - 30 s) is far from the plan's
    NP (the rolling mean from the 30th second: the start's surge is outside it), and the
    calibrated row went to IF 1.52: once refused as if the user had typed it ("--target-if
    must lie in (0, 1.5], got 1.517..."). The rows' targets are not the goal: the plan keeps
    IF <= 0.75, computed again on the 1-s grid."""
    flat = tmp_path / "flat5000.csv"
    flat.write_text("distance_m,elevation_m\n0,10\n5000,10\n")
    route = load_route(str(flat))
    plan = solve_goal(route, CP, OcpSettings(),
                      RideGoal(intensity=IntensityGoal(if_max=0.75))).plan
    assert plan.converged
    assert _figures(plan)["intensity_factor"] <= 0.75 + 1e-3


def test_an_intensity_goal_on_a_ride_shorter_than_np_s_window_is_refused(tmp_path,
                                                                         capsys) -> None:
    """NP is a 30-s rolling mean: a ride of 8 s has none, and the bound's rows (T - 30 s)
    forced the plan to coast for 30 s at 0 W. Refused, exit 2, nothing written."""
    short = tmp_path / "short.csv"
    short.write_text("distance_m,elevation_m\n0,10\n100,10\n")
    out = tmp_path / "out"
    rc = main(["optimize", str(short), "--target-if", "0.75", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "needs a ride of more than 30 s" in err and not out.exists()
