"""Typed results: one status vocabulary with success and message, typed statistics that
serialise into the summary under the documented keys."""

from __future__ import annotations

import json

import pytest

from ebike_ocp.io.json_text import finite_or_null
from ebike_ocp.plan.stats import DpStats, NlpStats
from ebike_ocp.plan.status import Status, status_label


@pytest.mark.parametrize(
    "value, success",
    [("optimal", True), ("locally_optimal", True), ("optimal_on_grid", True),
     ("acceptable", True), ("finished", True),
     ("did not finish", False), ("infeasible", False), ("failed", False)],
)
def test_every_status_says_whether_it_succeeded(value: str, success: bool) -> None:
    s = Status.parse(value)
    assert s.value == value and s.success is success
    assert json.dumps({"status": s}) == json.dumps({"status": value})  # a str in summary.json


def test_statuses_read_as_what_is_true() -> None:
    """What people read: an NLP is locally optimal, a DP optimal on its grid; a ride's status
    is not a solver's convergence; unknown values are shown as they are."""
    assert Status.LOCALLY_OPTIMAL.label == "locally optimal"
    assert Status.OPTIMAL_ON_GRID.label == "optimal on its grid"
    assert "older version" in Status.OPTIMAL.label  # only read from old summaries
    assert Status.ACCEPTABLE.converged and not Status.FINISHED.converged
    assert not Status.FAILED.converged and not Status.INFEASIBLE.success
    assert status_label("locally_optimal") == "locally optimal"
    assert status_label("did not finish") == "did not finish"
    assert status_label("worker lost") == "worker lost" and status_label(None) == ""


def test_an_unknown_status_is_a_failure() -> None:
    assert Status.parse("Maximum_Iterations_Exceeded") is Status.FAILED
    assert Status.parse(None) is Status.FAILED


def test_stats_serialise_to_the_documented_summary_keys() -> None:
    nlp = NlpStats("ipopt", "Solve_Succeeded", 36, 1.0, 0.1, 2.0, 1000, 1e-9, {"g": 1e-9}, 0.0)
    assert set(nlp.as_dict()) >= {"solver_status", "iterations", "build_time_s", "guess_time_s",
                                  "solve_time_s", "n_variables", "constraint_violation",
                                  "constraint_violation_by_group"}
    dp = DpStats("dp", 1.0, {}, 1, 1.0, 0.5, 0.5, 1, 1.0, 1.0, 1.0, 1.0)
    assert {"dp_value_s", "grid", "solve_time_s", "peak_memory_mb"} <= set(dp.as_dict())
    json.dumps(nlp.as_dict())
    json.dumps(dp.as_dict())


def test_a_plan_reports_status_success_and_message(climb_route, paper_params) -> None:
    from ebike_ocp.ocp import OcpSettings
    from ebike_ocp.ocp.receding import ShrinkingHorizonPlanner

    planner = ShrinkingHorizonPlanner(climb_route, paper_params, OcpSettings(dx_m=500.0),
                                      max_wall_time_s=3600.0)
    first = planner.initial_plan()
    # IPOPT is a local method: its success is a local optimum, and says so
    assert first.plan.status is Status.LOCALLY_OPTIMAL and first.plan.success
    assert first.plan.summary["status"] == "locally_optimal"
    assert first.plan.summary["optimality"] == "locally optimal"
    assert "local optimum" in first.plan.message
    # a re-plan is the same result type as a solve, with its cost read from the plan
    state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[3]
    rp = planner.replan(3, state)
    assert type(rp) is type(first)
    assert rp.converged and rp.node == 3 and rp.iterations == rp.plan.summary["iterations"]


def test_a_ride_reports_typed_simulator_statistics(climb_route, paper_params) -> None:
    """The simulator's figures are a SimStats serialised under the documented keys, and they
    add up: the energy account's battery and rider figures, the clipped-step counters."""
    from ebike_ocp.plan.stats import SimStats
    from ebike_ocp.sim import AggressiveStrategy, SimSettings, simulate

    sim = simulate(climb_route, paper_params, AggressiveStrategy(), SimSettings(dt_s=1.0))
    s = sim.plan.summary
    assert isinstance(sim.stats, SimStats)
    assert SimStats.from_summary(s) == sim.stats
    assert {"stops", "rest_time_s", "rider_rest_time_s", "clipped_steps", "counters",
            "energy_wh", "battery_energy_wh", "rider_work_wh", "energy_residual_rel",
            "dt_s", "sample_m", "drivetrain_model", "strategy", "route_distance_m"} <= set(s)
    st_ = sim.stats
    assert st_.battery_energy_wh == st_.energy_wh["battery_terminal_wh"] > 0.0
    assert st_.rider_work_wh == st_.energy_wh["rider_work_wh"] > 0.0
    assert st_.clipped_steps == (st_.counters["rider_clipped_steps"]
                                 + st_.counters["motor_clipped_steps"])
    assert st_.route_distance_m == climb_route.total_distance_m and st_.dt_s == 1.0
    assert abs(st_.energy_residual_rel) < 0.01
    json.dumps(st_.as_dict())
    # a summary that is not a ride's has no simulator statistics
    assert SimStats.from_summary({"method": "nlp", "status": "locally_optimal"}) is None


def test_every_method_carries_the_common_typed_summary(paper_params, tmp_path) -> None:
    """The NLP, the DP, the simulator and the MPC build their summary through one typed
    PlanSummary: each summary.json holds the common section (method, status, the ride's
    figures) under the same key set, and reads back into its sections with its settings apart
    from what the run computed."""
    import numpy as np

    from ebike_ocp.dp import DPSettings, solve_route_dp
    from ebike_ocp.mpc.controller import MpcConfig
    from ebike_ocp.mpc.scenarios import SCENARIOS
    from ebike_ocp.ocp import OcpSettings, solve_route
    from ebike_ocp.plan.stats import SimStats
    from ebike_ocp.plan.summary import (
        COMMON_KEYS,
        SETTINGS_KEYS,
        CommonFigures,
        PlanSummary,
        write_summary,
    )
    from ebike_ocp.routes import Route
    from ebike_ocp.sim import AggressiveStrategy, SimSettings, simulate
    from ebike_ocp.studies.closed_loop import run_mpc

    x = np.linspace(0.0, 6000.0, 121)
    route = Route.from_profile(x, 40.0 * np.sin(x / 900.0) + 0.02 * x, name="synthetic-6km")
    p = paper_params
    summaries = {
        "nlp": solve_route(route, p, OcpSettings(dx_m=250.0)).plan.summary,
        "dp": solve_route_dp(route, p, DPSettings(dv_mps=0.88, dsof=0.084,
                                                  dsoc=0.048)).plan.summary,
        "sim:aggressive": simulate(route, p, AggressiveStrategy(),
                                   SimSettings(dt_s=1.0)).plan.summary,
        "mpc": run_mpc(route, p, SCENARIOS["headwind"],
                       MpcConfig(dx_m=250.0, max_wall_time_s=3600.0),
                       SimSettings(dt_s=1.0)).summary,
    }
    commons = {m: CommonFigures.from_summary(s) for m, s in summaries.items()}
    for method, common in commons.items():
        assert common is not None, method
        assert common.method == method and common.ride.route == "synthetic-6km"
        assert set(common.as_dict()) == set(COMMON_KEYS)
        assert common.as_dict() == {k: summaries[method][k] for k in COMMON_KEYS}
        # every method says which e-bike and parameters it ran with, as a setting
        read = PlanSummary.from_dict(summaries[method], SimStats)
        assert {"ebike", "params"} <= set(read.settings) <= SETTINGS_KEYS
        assert read.to_dict() == summaries[method]  # the sections are the whole summary
        assert not set(read.figures) & SETTINGS_KEYS
    assert PlanSummary.from_dict(summaries["mpc"], SimStats).stats is not None
    assert PlanSummary.from_dict(summaries["nlp"], SimStats).stats is None
    # one serialiser: what it writes reads back as the same summary
    path = write_summary(tmp_path / "summary.json", PlanSummary.from_dict(summaries["nlp"]))
    text = path.read_text()
    assert json.loads(text) == finite_or_null(summaries["nlp"])
    # strict JSON: the unlimited rider-power step (inf) is null, not Infinity
    assert "Infinity" not in text and "NaN" not in text
    assert json.loads(text)["params"]["limits"]["rider_step_max_w"] is None
    with pytest.raises(ValueError, match="common keys"):
        PlanSummary.from_dict({"method": "nlp"})
    with pytest.raises(ValueError, match="two sections"):
        PlanSummary(PlanSummary.from_dict(summaries["nlp"]).common, settings={"status": "x"})
