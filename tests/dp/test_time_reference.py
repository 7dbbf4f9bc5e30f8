"""The long-ride decline's time reference (dp/solve.py): its first pass on stages twice as
long and a speed grid twice as coarse, ridden on those stages, gives the next pass its
reference; the plan is the one a fine first pass leads to, within 0.01 %."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.dp import solve as dp_solve
from ebike_ocp.mesh import MeshInputs
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider

COARSE = DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048)


def test_the_coarse_mesh_keeps_the_roads_rise_and_wind():
    rng = np.random.default_rng(5)
    n = 37
    nodes = np.linspace(0.0, 37 * 50.0, n + 1)
    grade = 0.08 * rng.standard_normal(n)
    wind = rng.uniform(-3.0, 3.0, n)
    elev = np.concatenate([[10.0], 10.0 + np.cumsum(grade * 50.0)])
    fine = MeshInputs(nodes, elev, grade, wind)
    coarse = dp_solve._coarse_mesh(fine, 2)
    assert coarse.n_intervals == 19 and coarse.uniform
    assert coarse.nodes_m[0] == 0.0 and coarse.nodes_m[-1] == nodes[-1]
    # the same rise and the same wind integral over the whole road and at the nodes shared
    assert np.sum(coarse.grade * coarse.h_m) == pytest.approx(np.sum(grade * 50.0), abs=1e-9)
    assert np.sum(coarse.headwind_mps * coarse.h_m) == pytest.approx(np.sum(wind * 50.0),
                                                                     abs=1e-9)
    assert np.allclose(coarse.elevation_m, np.interp(coarse.nodes_m, nodes, elev))


def test_a_coarse_first_pass_leads_to_the_fine_first_passs_plan(hilly, monkeypatch):
    p = load_rider("trained-amateur").apply(Params())
    coarse = solve_route_dp(hilly, p, COARSE).plan
    ref = coarse.summary["elapsed_time_reference"]
    assert "2 times as long" in ref["method"]
    assert ref["converged"] and ref["passes"] >= 2
    monkeypatch.setattr(dp_solve, "FIRST_PASS_MIN_STAGES", 10**9)  # the fine first pass
    fine = solve_route_dp(hilly, p, COARSE).plan
    assert "times as long" not in fine.summary["elapsed_time_reference"]["method"]
    assert coarse.travel_time_s == pytest.approx(fine.travel_time_s, rel=1e-4)


def test_a_short_route_and_a_rider_without_decline_make_no_coarse_pass(hilly, monkeypatch):
    calls = []
    real = dp_solve._one_pass

    def counted(mesh, *args, **kwargs):
        calls.append(mesh.n_intervals)
        return real(mesh, *args, **kwargs)

    monkeypatch.setattr(dp_solve, "_one_pass", counted)
    solve_route_dp(hilly, Params(), COARSE)  # the paper's rider: one pass, no reference
    assert len(calls) == 1
    calls.clear()
    monkeypatch.setattr(dp_solve, "FIRST_PASS_MIN_STAGES", 10**9)
    solve_route_dp(hilly, load_rider("trained-amateur").apply(Params()), COARSE)
    assert len(set(calls)) == 1  # every pass on the route's own stages
