"""Typed results: one status vocabulary with success and message, typed statistics that
serialise into the summary under the documented keys."""

from __future__ import annotations

import json

import pytest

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
