"""The DP on real routes: against the NLP, and through the independent re-integration."""

from __future__ import annotations

import pytest

from ebike_ocp.checks import constraint_report, integrate_plan
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.mesh import Road
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.plan import PLAN_COLUMNS


def test_plan_schema_and_summary(climb_dp):
    plan = climb_dp.plan
    assert list(plan.table.columns[: len(PLAN_COLUMNS)]) == list(PLAN_COLUMNS)
    s = plan.summary
    for key in ("method", "status", "travel_time_s", "grid", "solve_time_s", "peak_memory_mb",
                "drivetrain_model", "params", "final_soc", "max_sof", "distance_m"):
        assert key in s
    assert s["method"] == "dp" and s["status"] == "optimal" and s["drivetrain_model"] == "smooth"
    assert s["grid"]["n_v"] == 31 and s["grid"]["n_sof"] == 25 and s["grid"]["n_soc"] == 43


def test_dp_plan_passes_integration_check(climb, climb_dp, params):
    """The DP's plan is its ride on the route at 10 m: its rows are the road's cells, each
    with the controls the forward pass rode it with (dp/ride.py), so its controls held
    row by row re-integrate to the same ride, within v_max without a limiter."""
    road = Road.from_route(climb, params, 10.0)
    chk = integrate_plan(climb_dp.plan, params, road=road, limiter=True)
    assert chk.travel_time_rel_error < 0.001
    assert chk.max_v_mps <= params.limits.v_max_mps
    held = integrate_plan(climb_dp.plan, params, road=road)
    assert held.max_v_mps <= params.limits.v_max_mps * (1 + 1e-4)
    assert held.travel_time_rel_error < 0.001
    assert chk.max_abs_soc_error < 0.005 and chk.max_abs_sof_error < 0.005
    assert not any(constraint_report(climb_dp.plan, params).values())
    s = climb_dp.plan.summary
    assert s["forward_law"] == "track" and s["n_rows"] == len(climb_dp.plan.table)
    assert s["limiter_brake_energy_wh"] < 0.1  # the cells brake where the road needs it


def test_dp_close_to_nlp_on_the_climb(climb, climb_dp, params):
    nlp = solve_route(climb, params, OcpSettings(dx_m=125.0)).plan
    gap = climb_dp.plan.travel_time_s / nlp.travel_time_s - 1.0
    # Both ride the route at 10 m with v <= v_max along it. The DP's held 125 m controls on a
    # bumpy climb cost it 2-3 % against the NLP's refined mesh (docs/validation.md); it must
    # not be faster beyond its grid error (a few tenths of a percent here): it was 0.8 %
    # "faster" only while its cap held at the nodes alone.
    assert -0.005 < gap < 0.035
    assert climb_dp.plan.summary["forward_road"] == "route"


def test_gears_drivetrain(hilly, params):
    res = solve_route_dp(hilly, params, DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048,
                                                   drivetrain="gears"))
    assert res.plan.summary["drivetrain_model"] == "gears"
    chk = integrate_plan(res.plan, params, road=Road.from_route(hilly, params, 10.0),
                         limiter=True, cadence_model="gears")
    assert chk.travel_time_rel_error < 0.005


@pytest.mark.slow
def test_dp_converges_towards_nlp_on_the_climb(climb, params):
    nlp = solve_route(climb, params, OcpSettings(dx_m=125.0)).plan.travel_time_s
    gaps = []
    for dv, dsof, dsoc in [(0.88, 0.084, 0.048), (0.44, 0.042, 0.024), (0.33, 0.028, 0.012)]:
        res = solve_route_dp(climb, params, DPSettings(dv_mps=dv, dsof=dsof, dsoc=dsoc))
        gaps.append(res.plan.travel_time_s / nlp - 1.0)
    assert gaps[0] > gaps[1] > gaps[2]
