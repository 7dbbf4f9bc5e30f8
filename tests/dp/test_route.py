"""The DP on real routes: against the NLP, and through the independent re-integration."""

from __future__ import annotations

import json

import pytest

from ebike_ocp.checks.reintegration import constraint_report, integrate_plan
from ebike_ocp.cli import main
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.errors import InfeasibleError
from ebike_ocp.mesh import Road
from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan
from ebike_ocp.routes import load_route


def test_plan_schema_and_summary(climb_dp):
    plan = climb_dp.plan
    assert list(plan.table.columns[: len(PLAN_COLUMNS)]) == list(PLAN_COLUMNS)
    s = plan.summary
    for key in ("method", "status", "travel_time_s", "grid", "solve_time_s", "peak_memory_mb",
                "drivetrain_model", "params", "final_soc", "max_sof", "distance_m"):
        assert key in s
    assert s["method"] == "dp" and s["drivetrain_model"] == "smooth"
    assert s["status"] == "optimal_on_grid" and s["optimality"] == "optimal on its grid"
    assert s["grid"]["n_v"] == 31 and s["grid"]["n_sof"] == 25 and s["grid"]["n_soc"] == 85


def test_dp_plan_passes_integration_check(climb, climb_dp, params):
    """The DP's plan is its ride on the route at 10 m: its rows are the road's cells of the
    stages ridden cell by cell (dp/ride.py) and the stages ridden with held controls, with the
    rider braking at v_max inside a row; re-integrated that way it is the same ride."""
    road = Road.from_route(climb, params, 10.0)
    chk = integrate_plan(climb_dp.plan, params, road=road, limiter=True)
    assert chk.travel_time_rel_error < 0.001
    assert chk.max_v_mps <= params.limits.v_max_mps
    assert chk.max_abs_soc_error < 0.005 and chk.max_abs_sof_error < 0.005
    assert not any(constraint_report(climb_dp.plan, params).values())
    s = climb_dp.plan.summary
    assert s["forward_law"] == "best" and s["n_rows"] == len(climb_dp.plan.table)
    ways = s["forward_stages_by_way"]
    assert sum(ways.values()) == s["n_intervals"] and ways["track"] > 0 and ways["eager"] > 0
    # held 125 m controls brake 16 Wh away at v_max here; the cells brake where the road needs
    assert s["limiter_brake_energy_wh"] < 2.0


def test_dp_close_to_nlp_on_the_climb(climb_dp, climb_result):
    """Issue 10: ridden the same way (the route at 10 m, v <= v_max along it) the DP and the
    NLP differ by at most 0.5 %, the DP not faster beyond its grid error. Measured +0.37 %
    (DP on 50 m stages; on 125 m +0.8 %, with held 125 m controls +2.5 %; docs/model.md)."""
    nlp = climb_result.plan  # tests/conftest.py: the paper's bike at dx 125 m, refined
    gap = climb_dp.plan.travel_time_s / nlp.travel_time_s - 1.0
    assert -0.003 < gap <= 0.005  # the DP's grid error: a few tenths of a percent
    assert climb_dp.plan.summary["forward_road"] == "route"
    assert climb_dp.plan.summary["dx_m"] < 51.0


@pytest.mark.slow  # the command's DP over the climb, about 4 s
def test_dp_rides_the_climb_at_dx_500(tmp_path, params):
    """At 500 m stages the held controls of a stage holding a descent and a 13 % ramp stalled
    the bike (v < 0, then an IndexError in the table's fallback): the ride now follows the
    road cell by cell, and exits 0 with a plan within every bound along the road."""
    out = tmp_path / "dp500"
    assert main(["dp", "mt-tam-climb", "--dx", "500", "--rider", "paper", "--out",
                 str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert abs(s["dx_m"] - 500.0) < 1.0 and 1500.0 < s["travel_time_s"] < 1800.0
    plan = Plan.read(out)  # the command's own plan, ridden again on the road at 10 m
    chk = integrate_plan(plan, params, road=Road.from_route(load_route("mt-tam-climb"), params,
                                                           10.0), limiter=True)
    assert chk.max_v_mps <= params.limits.v_max_mps and chk.min_v_mps > 1.0
    assert chk.travel_time_rel_error < 0.001


def test_a_stage_that_cannot_be_ridden_is_infeasible_not_garbage(params):
    """Held controls at 500 m stall on the climb's 13 % ramp: exit 3's error, naming where."""
    with pytest.raises(InfeasibleError, match="stalls between"):
        solve_route_dp(load_route("mt-tam-climb"), params,
                       DPSettings(dx_m=500.0, forward_law="held"))


def test_gears_drivetrain(hilly, params):
    res = solve_route_dp(hilly, params, DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048,
                                                   drivetrain="gears"))
    assert res.plan.summary["drivetrain_model"] == "gears"
    chk = integrate_plan(res.plan, params, road=Road.from_route(hilly, params, 10.0),
                         limiter=True, cadence_model="gears")
    assert chk.travel_time_rel_error < 0.005


@pytest.mark.slow
def test_dp_converges_towards_nlp_on_the_climb(climb, params, climb_result):
    nlp = climb_result.plan.travel_time_s  # tests/conftest.py: the climb at dx 125 m
    gaps = []
    for dv, dsof, dsoc in [(0.88, 0.084, 0.048), (0.44, 0.042, 0.024), (0.33, 0.028, 0.012)]:
        res = solve_route_dp(climb, params, DPSettings(dv_mps=dv, dsof=dsof, dsoc=dsoc))
        gaps.append(res.plan.travel_time_s / nlp - 1.0)
    assert gaps[0] > gaps[1] > gaps[2]
