"""The NLP's memory budget on the refined mesh (issue 11's --max-memory-mb after issue 10's
adaptive mesh): the most intervals refinement can make, and the refinement stopping, saying
so, before a pass whose estimate exceeds the limit."""

from __future__ import annotations

from pathlib import Path

import pytest

from ebike_ocp.cli import main
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp.budget import (
    n_intervals_for,
    nlp_estimate,
    refined_mesh_bound,
    refinement_budget_stop,
)
from ebike_ocp.params import Params
from ebike_ocp.routes import Route


def test_the_bound_counts_uniform_nodes_and_road_edges() -> None:
    # the century at 125 m on the 10 m road: 1,214 + 16,3xx; no equal cuts (10 m < 4 x 4 m)
    n0 = n_intervals_for(163_000.0, 125.0)
    assert refined_mesh_bound(163_000.0, 125.0) == n0 + 16_301
    # a finer floor lets refinement cut inside a road cell: then up to length / min_dx more
    assert refined_mesh_bound(1000.0, 125.0, min_dx_m=1.0) == 8 + 101 + 1000


def test_the_stop_names_the_sizes_and_the_option() -> None:
    s = OcpSettings(max_memory_mb=300.0)
    assert refinement_budget_stop(1000, 2000, OcpSettings()) is None  # no limit
    assert refinement_budget_stop(1000, 2000, s) is None  # 120 + 39 + 78 MB
    msg = refinement_budget_stop(1000, 6000, s)
    assert msg is not None and "6,000" in msg and "1,000" in msg and "--max-memory-mb" in msg


@pytest.fixture(scope="module")
def refined(climb_result):
    return climb_result.plan  # tests/ocp/conftest.py: the climb at dx 125 m, refined


def test_refinement_stays_within_its_bound(refined, climb_route: Route) -> None:
    s = refined.summary
    assert len(s["mesh_refinement"]) > 1  # the climb is refined
    assert s["n_intervals"] <= refined_mesh_bound(climb_route.total_distance_m, 125.0)
    assert "mesh_refinement_stopped" not in s


def test_refinement_stops_at_the_memory_limit(refined, climb_route: Route, paper_params: Params,
                                              tmp_path: Path, capsys) -> None:
    n0 = refined.summary["mesh_refinement"][0]["n_intervals"]
    # room for the uniform mesh, not for it and a refined one together
    limit = nlp_estimate(n0, 2)[0] + 1.5
    res = solve_route(climb_route, paper_params, OcpSettings(dx_m=125.0, max_memory_mb=limit,
                                                                  measure_secondary_cost=False))
    s = res.plan.summary
    assert res.plan.converged and s["n_intervals"] == n0 and len(s["mesh_refinement"]) == 1
    assert "mesh refinement stopped" in s["mesh_refinement_stopped"]
    # the unrefined plan is the one the along-road audit flags (test_along_road), so the
    # stop is not silent: the command says it on stdout
    code = main(["optimize", "mt-tam-climb", "--rider", "paper", "--max-memory-mb",
                 f"{limit:.3f}", "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert code == 0 and "note: mesh refinement stopped" in out, out + err


def test_a_bad_limit_is_an_input_error() -> None:
    from ebike_ocp.errors import InputError

    with pytest.raises(InputError, match=r"ocp\.max_memory_mb = -1\.0"):
        OcpSettings(max_memory_mb=-1.0)
