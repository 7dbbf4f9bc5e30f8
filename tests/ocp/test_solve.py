"""The collocation NLP: convergence, physical honesty, constraints, failure reporting."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.checks.reintegration import constraint_report, integrate_plan
from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import PLAN_COLUMNS
from ebike_ocp.routes import Route

#: The same plans without the secondary criterion's cost measured (one more solve of the final
#: mesh, for the travel time alone): for the tests that do not look at that cost.
PLAN_ONLY = {"measure_secondary_cost": False}


def test_converges_and_reports_solver_figures(climb_result) -> None:
    s = climb_result.plan.summary
    assert s["status"] == "locally_optimal"
    assert s["solver_status"] == "Solve_Succeeded"
    assert s["iterations"] > 0
    assert s["constraint_violation"] < 1e-6
    assert s["build_time_s"] > 0 and s["solve_time_s"] > 0
    assert list(climb_result.plan.table.columns) == list(PLAN_COLUMNS)
    assert s["params"]["rider"]["mvc_n"] == 1000.0


def test_plan_is_reproduced_by_independent_fine_integration(
    climb_result, climb_route, paper_params
) -> None:
    # RK4 at 2 m steps, open loop under the plan's controls, on the road the NLP saw.
    check = integrate_plan(
        climb_result.plan, paper_params, road=climb_result.mesh.road(), step_m=2.0
    )
    assert check.travel_time_rel_error < 0.005
    assert check.max_abs_soc_error < 0.02
    assert check.max_abs_sof_error < 0.02


def test_every_constraint_holds_at_every_node(climb_result, paper_params) -> None:
    report = constraint_report(climb_result.plan, paper_params)
    assert report == dict.fromkeys(report, 0.0)


def test_optimal_rider_rides_on_the_fatigue_limit_and_spends_the_battery(climb_result) -> None:
    t = climb_result.plan.table
    # MODEL.md: the optimal rider spends most of the ride on the fatigue limit (or at the
    # 500 W power limit, which sits just above the 494 W sustainable at 90 rpm).
    on_limit = (t["f_max_n"] - t["f_rider_n"] < 0.02 * t["f_max_n"]) | (t["p_rider_w"] > 495.0)
    h = np.diff(t["distance_m"].to_numpy(float))  # rows of a terrain mesh are not equal
    assert float(np.sum(on_limit.to_numpy()[:-1] * h) / np.sum(h)) > 0.8
    assert t["soc"].min() < 0.05
    assert (t["p_em_w"] < -50).any()  # regenerates somewhere (descents at the speed limit)


def test_beats_an_easy_reference_ride(climb_result, climb_route, paper_params) -> None:
    # Any feasible ride is slower: the initial guess (even pacing at steady speeds) is one.
    from ebike_ocp.mesh import mesh_inputs
    from ebike_ocp.ocp.initial_guess import initial_guess

    mesh = mesh_inputs(climb_route, 125.0, paper_params)
    states, _ = initial_guess(
        mesh.nodes_m, mesh.grade, mesh.headwind_mps, paper_params, np.array([5.0, 0.0, 1.0])
    )
    guess_time = np.sum(np.diff(mesh.nodes_m) / states[0, 1:])
    assert climb_result.plan.travel_time_s < guess_time


def test_final_soc_bound_is_respected(short_climb, paper_params) -> None:
    # the climb's first 5 km: the free plan ends at SOC 0.63 there, so a bound of 0.75 binds
    free = solve_route(short_climb, paper_params, OcpSettings(dx_m=250.0, **PLAN_ONLY))
    assert free.plan.summary["final_soc"] < 0.75  # 0.63 measured
    res = solve_route(short_climb, paper_params, OcpSettings(dx_m=250.0, soc_final_min=0.75,
                                                                  **PLAN_ONLY))
    assert res.plan.summary["final_soc"] >= 0.75 - 1e-6
    assert res.plan.travel_time_s > free.plan.travel_time_s


def test_legendre_and_higher_degree_agree_with_radau(short_climb, paper_params) -> None:
    # Each scheme samples the road in cells of its own; on a fine mesh they must agree (a
    # relative bound, as on the whole climb; its first 5 km hold the same 10 m road cells).
    times = [
        solve_route(short_climb, paper_params, OcpSettings(dx_m=62.5, scheme=s, degree=d,
                                                          measure_secondary_cost=False))
        .plan.travel_time_s
        for s, d in (("radau", 2), ("legendre", 3))
    ]
    assert times[1] == pytest.approx(times[0], rel=5e-3)


def test_unreachable_final_soc_is_reported_as_infeasible(paper_params: Params) -> None:
    flat = Route.from_profile(np.array([0.0, 1000.0]), np.array([0.0, 0.0]), name="flat-1km")
    low_battery = paper_params.replace(initial={"soc": 0.4})
    with pytest.raises(InfeasibleError) as err:
        solve_route(flat, low_battery, OcpSettings(dx_m=100.0, soc_final_min=1.0))
    msg = str(err.value)
    assert "did not converge" in msg and "SOC >= 1" in msg


def test_failed_solve_is_never_labelled_optimal(climb_route, paper_params) -> None:
    res = solve_route(
        climb_route, paper_params, OcpSettings(dx_m=125.0, ipopt={"max_iter": 3}),
        raise_on_failure=False,
    )
    assert res.plan.summary["status"] == "failed"
    assert res.plan.summary["solver_status"] == "Maximum_Iterations_Exceeded"
    assert not res.plan.converged


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [({"dx_m": 0.0}, "ocp.dx_m = 0: must lie between 1 and 5000 m"),
     ({"soc_final_min": 1.5}, "ocp.soc_final_min = 1.5: must lie between 0 and 1"),
     ({"sof_max": 0.0}, r"ocp.sof_max = 0: must lie in \(0, 1\]"),
     ({"max_memory_mb": -1.0}, "ocp.max_memory_mb = -1.0: must be a positive"),
     ({"degree": 0}, "degree")],
)
def test_bad_settings_are_input_errors(kwargs: dict, fragment: str) -> None:
    """The library names the field and its value (issue 21); the CLI says its flag."""
    with pytest.raises(InputError, match=fragment):
        OcpSettings(**kwargs)


def test_mpc_mesh_step_is_checked_before_the_budget_divides_by_it(tmp_path) -> None:
    """``mpc --dx 0`` was a ZeroDivisionError traceback (the NLP budget's interval count)."""
    from ebike_ocp.cli import main

    rc = main(["mpc", "mt-tam-climb", "--dx", "0", "--out", str(tmp_path / "m")])
    assert rc == 2 and not (tmp_path / "m").exists()


def test_wind_slows_a_ride_into_it_and_the_plan_carries_it(short_climb, paper_params) -> None:
    calm = solve_route(short_climb, paper_params, OcpSettings(dx_m=125.0, **PLAN_ONLY)).plan
    heading = float(np.mean(short_climb.heading_rad))
    wind_from = float(np.degrees(heading))  # blowing from where the route goes, on average
    windy = paper_params.replace(environment={"wind_speed_mps": 5.0, "wind_from_deg": wind_from})
    res = solve_route(short_climb, windy, OcpSettings(dx_m=125.0, **PLAN_ONLY))
    assert "headwind_mps" in res.plan.table.columns
    assert res.plan.travel_time_s > calm.travel_time_s
    check = integrate_plan(res.plan, windy, road=res.mesh.road())
    assert check.travel_time_rel_error < 0.005
