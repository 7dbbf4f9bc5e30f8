"""optimize's notes on its passes: a refinement stopped by its budget, and a terrain first
mesh that failed and was solved again on the uniform one (ocp.solve._terrain_failure)."""

from __future__ import annotations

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
