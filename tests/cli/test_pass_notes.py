"""optimize's notes on its passes: a refinement stopped by its budget, and a terrain first
mesh that failed and was solved again on the uniform one (ocp.solve._terrain_failure)."""

from __future__ import annotations

import pytest

from ebike_ocp.cli.optimize_cmd import _pass_notes


def test_no_notes_for_an_ordinary_plan() -> None:
    assert _pass_notes({"mesh_refinement": []}) == []


def test_the_fallback_and_the_budget_are_told() -> None:
    s = {"mesh_refinement_stopped": "the refinement's memory budget",
         "first_mesh_fallback": {"return_status": "Maximum_Iterations_Exceeded",
                                 "iterations": 1091, "solve_time_s": 61.2}}
    notes = _pass_notes(s)
    assert notes[0] == "the refinement's memory budget"
    assert "did not converge (IPOPT Maximum_Iterations_Exceeded, 1091 iterations, 61 s)" in (
        notes[1]) and "uniform mesh" in notes[1]


def test_one_printer_of_the_rider_power_steps_for_every_command() -> None:
    """optimize and dp print the same line (cli.common.steps_line); dp adds how its method
    applied the limits where the plan is limited."""
    from ebike_ocp.cli.common import steps_line

    free = {"rider_power_steps": {"jumps_over_step": 46, "step_w": 50.0,
                                  "zero_rows_on_climbs": 0, "limited": False, "how": "x"}}
    assert steps_line({}) is None
    assert steps_line(free) == steps_line(free, how=True)
    assert "(not limited: --followable" in str(steps_line(free))
    limited = {"rider_power_steps": {**free["rider_power_steps"], "limited": True,
                                     "jumps_over_step": 12, "how": "chosen, not enforced"}}
    assert steps_line(limited) == ("rider power: 12 jumps over 50 W between rows of steady "
                                   "grade, 0 rows coasting on climbs")
    assert str(steps_line(limited, how=True)).endswith("(chosen, not enforced)")


def test_mpc_prints_the_same_steps_line(capsys: pytest.CaptureFixture[str]) -> None:
    """mpc's summary lines end with the rider-power steps line optimize and dp print."""
    from ebike_ocp.cli import mpc_cmd

    s = {"status": "finished", "travel_time_s": 1800.0, "first_plan_time_s": 1790.0,
         "final_soc": 0.1, "replans": 3, "replans_on_drift": 0, "fallbacks": 0,
         "replan_time_median_s": 0.01, "replan_time_p95_s": 0.02, "replan_time_max_s": 0.03,
         "closed_loop_wall_time_s": 1.0, "messages": [],
         "breaches": {"rider_overask_steps": 0, "rider_overask_over_1pct_steps": 0,
                      "battery_empty_time_s": 0.0},
         "rider_factor_estimate": {"CP": 1.0},
         "rider_power_steps": {"jumps_over_step": 0, "step_w": 50.0, "zero_rows_on_climbs": 0,
                               "limited": True, "how": "enforced by each re-plan's NLP"}}
    mpc_cmd._echo_run(s)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("rider power: 0 jumps") and "re-plan's NLP" in last
