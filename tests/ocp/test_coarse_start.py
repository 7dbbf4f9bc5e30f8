"""The first mesh's coarse start: every k-th node solved first, its answer the first mesh's
starting point; and the refinement's cut of an interval over the cap at every road edge."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.mesh import Road, collocation_scheme, mesh_on_nodes
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp.solve import (
    COARSE_START_EVERY,
    COARSE_START_EVERY_FADING_MOTOR,
    COARSE_START_MIN_INTERVALS,
    coarse_every,
    refined_mesh,
)
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route


@pytest.fixture(scope="module")
def cp_params() -> Params:
    return load_rider("trained-amateur").apply(Params())


@pytest.fixture(scope="module")
def both(climb_route: Route, cp_params: Params):
    """The climb's default plan with and without the coarse start (one pass each)."""
    on = solve_route(climb_route, cp_params, OcpSettings(refine_rounds=0))
    off = solve_route(climb_route, cp_params, OcpSettings(refine_rounds=0,
                                                          coarse_start_every=1))
    return on.plan, off.plan


def test_coarse_start_solves_every_kth_node_first(both) -> None:
    on, _ = both
    s = on.summary
    c = s["coarse_start"]
    n = s["n_intervals"]
    assert n >= COARSE_START_MIN_INTERVALS and c["every_nth_node"] == 5
    assert c["n_intervals"] == int(np.ceil(n / 5))  # every 5th node of the first mesh
    assert c["solver_status"] == "Solve_Succeeded"
    assert s["mesh_refinement"][0]["warm_start"] == "coarse mesh (primal)"
    # its work is counted: the totals hold the coarse pass and the first mesh's
    assert s["iterations_total"] == c["iterations"] + s["mesh_refinement"][0]["iterations"]
    # coarser controls ride slower: the coarse plan's time is above the first mesh's
    assert c["travel_time_s"] > on.travel_time_s


def test_coarse_start_reaches_the_same_plan_as_the_initial_guess(both) -> None:
    on, off = both
    assert "coarse_start" not in off.summary
    assert off.summary["mesh_refinement"][0]["warm_start"] == "initial guess"
    assert on.converged and off.converged
    # a local method from two starts: the same local optimum, to a few parts in 10^4
    assert on.travel_time_s == pytest.approx(off.travel_time_s, rel=3e-4)
    v_on, v_off = on.column("v_mps"), off.column("v_mps")
    assert np.max(np.abs(v_on - v_off)) < 0.25  # m/s, row by row on the same mesh


def test_no_coarse_start_on_a_short_route(short_climb: Route, cp_params: Params) -> None:
    plan = solve_route(short_climb, cp_params, OcpSettings(refine_rounds=0)).plan
    assert plan.summary["n_intervals"] < COARSE_START_MIN_INTERVALS
    assert "coarse_start" not in plan.summary


@pytest.mark.parametrize(("field", "value"), [("coarse_start_every", 0),
                                              ("coarse_start_every", 2.5),
                                              ("coarse_start_mu", 0.0),
                                              ("coarse_start_mu", float("nan"))])
def test_coarse_start_settings_are_checked(field: str, value: float) -> None:
    with pytest.raises(InputError, match=field):
        OcpSettings(**{field: value})


def test_the_coarse_start_spacing_is_chosen_by_the_motor(cp_params: Params) -> None:
    """Every 5th node on the paper's bike, every 3rd where the assist fades at a cut-off (its
    coarse plan is farther from the first mesh's answer: docs/performance.md); a setting wins."""
    eu = with_ebike(cp_params, "eu-pedelec")
    assert coarse_every(OcpSettings(), cp_params) == COARSE_START_EVERY == 5
    assert coarse_every(OcpSettings(), eu) == COARSE_START_EVERY_FADING_MOTOR == 3
    assert coarse_every(OcpSettings(coarse_start_every=4), eu) == 4
    assert OcpSettings.accurate().coarse_start_every == 1


def test_an_interval_over_the_cap_is_cut_at_every_road_edge(climb_route: Route,
                                                            cp_params: Params) -> None:
    road = Road.from_route(climb_route, cp_params, 10.0)
    scheme = collocation_scheme(2, "radau")
    nodes = road.edges_m[::10]  # 100 m intervals on the 10 m road
    mesh = mesh_on_nodes(climb_route, nodes, cp_params, scheme)
    split = np.zeros(mesh.n_intervals, bool)
    split[[3, 7]] = True
    over = np.zeros_like(split)
    over[7] = True
    fine = refined_mesh(climb_route, cp_params, mesh, split, road, OcpSettings(), over=over)
    def inside(x: np.ndarray, i: int) -> np.ndarray:
        return x[(x >= nodes[i]) & (x <= nodes[i + 1])]

    assert len(inside(fine.nodes_m, 3)) == OcpSettings().refine_split + 1  # in equal parts
    # over the cap: one road cell each
    assert np.array_equal(inside(fine.nodes_m, 7), inside(road.edges_m, 7))
    assert fine.n_intervals == mesh.n_intervals + 3 + 9


def test_a_failed_start_from_the_coarse_mesh_falls_back_and_is_counted(
        climb_route: Route, cp_params: Params, monkeypatch: pytest.MonkeyPatch) -> None:
    from ebike_ocp.ocp import solve as solve_module

    real = solve_module.solve_with_time_reference
    spent: list[int] = []

    def fail_the_coarse_start(*args, **kwargs):
        raw, info = real(*args, **kwargs)
        if kwargs.get("guess_w") is not None and kwargs.get("warm") is None:
            spent.append(int(raw["stats"]["iter_count"]))
            raw["stats"] = {**raw["stats"], "success": False}  # as if IPOPT had failed
        return raw, info

    monkeypatch.setattr(solve_module, "solve_with_time_reference", fail_the_coarse_start)
    plan = solve_route(climb_route, cp_params, OcpSettings(refine_rounds=0)).plan
    first = plan.summary["mesh_refinement"][0]
    assert plan.converged and spent
    assert first["warm_start"] == "initial guess (from the coarse mesh failed)"
    # the failed start's iterations are counted with the fallback's
    assert first["iterations"] > spent[0]


def test_a_failed_terrain_mesh_is_solved_again_on_the_uniform_one(
        climb_route: Route, cp_params: Params, monkeypatch: pytest.MonkeyPatch) -> None:
    """The first mesh's solve failing short of a proof of infeasibility (IPOPT's iteration
    limit: the EU pedelec with a cut-off taper of 1 km/h) is solved again on the uniform mesh
    from the initial guess, and the summary says so and counts the failed attempt's work."""
    from ebike_ocp.ocp import solve as solve_module

    real = solve_module._first_pass
    calls: list[str] = []

    def failing_terrain(*args: Any) -> Any:
        settings = args[2]
        mesh, solvers, passed, start = real(*args)
        calls.append(settings.first_mesh)
        if settings.first_mesh == "terrain":
            passed.raw["stats"] = {**passed.raw["stats"], "success": False}
            passed.raw["return_status"] = "Maximum_Iterations_Exceeded"
        return mesh, solvers, passed, start

    monkeypatch.setattr(solve_module, "_first_pass", failing_terrain)
    plan = solve_route(climb_route, cp_params, OcpSettings(refine_rounds=0)).plan
    assert calls == ["terrain", "uniform"]
    fb = plan.summary["first_mesh_fallback"]
    assert fb["return_status"] == "Maximum_Iterations_Exceeded" and fb["iterations"] > 0
    assert plan.converged and "coarse_start" not in plan.summary
    assert plan.summary["mesh_refinement"][0]["warm_start"] == "initial guess"
    rounds = plan.summary["mesh_refinement"]
    assert plan.summary["iterations_total"] == fb["iterations"] + sum(
        r["iterations"] for r in rounds)


@pytest.mark.parametrize(("status", "first_mesh", "retried"), [
    ("Maximum_Iterations_Exceeded", "terrain", True),
    ("Restoration_Failed", "terrain", True),
    ("Infeasible_Problem_Detected", "terrain", False),  # a proof: the reason is reported
    ("Solve_Succeeded", "terrain", False),
    ("Maximum_Iterations_Exceeded", "uniform", False),  # nothing to fall back to
])
def test_which_failures_fall_back(status: str, first_mesh: str, retried: bool) -> None:
    from ebike_ocp.ocp.solve import _Pass, _terrain_failure

    raw = {"stats": {"success": status == "Solve_Succeeded"}, "return_status": status,
           "solve_time_s": 1.0}
    passed = _Pass(raw, 1000, None, 0.1)
    got = _terrain_failure(passed, None, OcpSettings(first_mesh=first_mesh), None)
    assert (got is not None) == retried
