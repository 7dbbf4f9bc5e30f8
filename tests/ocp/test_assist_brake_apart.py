"""No interval of a plan assists while it brakes: where the refinement cannot cut such an
interval (the road's 10 m cells at the speed cap), the final mesh is solved again with the
smaller of the two capped (ocp.solve.assist_and_brake_apart)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp import solve as solve_mod
from ebike_ocp.ocp.refine import ASSIST_THRESHOLD_W, BRAKE_THRESHOLD_N
from ebike_ocp.ocp.transcription import N_CONTROLS, variable_bounds
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route, load_route


@pytest.fixture(scope="module")
def capped_descent() -> tuple[Route, Params]:
    """mt-tam-climb's first 1.3 km (its dip included) on a 250 W bike held to 25 km/h:
    the trained amateur's plan assisted at 250 W against the brake there."""
    r = load_route("mt-tam-climb")
    m = r.distance_m <= 1300.0
    route = Route.from_profile(r.distance_m[m], r.elevation_m[m], name="climb-1.3k",
                               heading_rad=r.heading_rad[m])
    p = load_rider("trained-amateur").apply(Params()).replace(
        motor={"p_motoring_max_w": 250.0}, limits={"v_max_mps": 6.94})
    return route, p


def _fights(plan) -> int:
    return int(np.sum((plan.column("p_em_w")[:-1] > ASSIST_THRESHOLD_W)
                      & (plan.column("brake_n")[:-1] > BRAKE_THRESHOLD_N)))


@pytest.fixture(scope="module")
def apart(capped_descent):
    route, p = capped_descent
    return solve_route(route, p, OcpSettings())


def test_a_plan_that_assisted_against_the_brake_no_longer_does(apart) -> None:
    res = apart
    rounds = res.plan.summary["mesh_refinement"]
    assert res.plan.converged and _fights(res.plan) == 0
    # on a full battery the windows' held ends left the charge nowhere to go: the fight moved
    # inside its window, and the whole mesh was solved again
    assert any(r["warm_start"].startswith("windows, assist and brake apart") for r in rounds)
    assert rounds[-1]["warm_start"].startswith("primal-dual, assist and brake apart")
    assert rounds[-1]["intervals_assist_while_braking"] == 0
    assert rounds[-1]["intervals_over_v_max"] == 0  # the cap still holds between the rows
    # the same ride to a few hundredths of a second: what the brake took, the motor now
    # does not give
    assert res.plan.travel_time_s == pytest.approx(rounds[-2]["travel_time_s"], rel=1e-4)
    # the result's transcription is the NLP's own (its caps were that pass's)
    assert res.transcription.control_caps is None


def test_with_room_in_the_battery_windows_keep_them_apart(capped_descent) -> None:
    # started at 70 % the charge the caps save stays in the battery: one pass in a window
    # around the interval, the rest of the plan kept
    route, p = capped_descent
    res = solve_route(route, p.replace(initial={"soc": 0.7}), OcpSettings())
    rounds = res.plan.summary["mesh_refinement"]
    assert res.plan.converged and _fights(res.plan) == 0
    assert rounds[-2]["intervals_assist_while_braking"] >= 1
    assert rounds[-1]["warm_start"].startswith("windows, assist and brake apart")
    assert rounds[-1]["windows"]["intervals"] < rounds[-1]["n_intervals"]
    assert rounds[-1]["intervals_over_v_max"] == 0
    assert res.plan.travel_time_s == pytest.approx(rounds[-2]["travel_time_s"], rel=1e-4)


def test_without_the_pass_the_plan_assists_against_the_brake(capped_descent,
                                                               monkeypatch) -> None:
    route, p = capped_descent
    monkeypatch.setattr(solve_mod, "APART_PASSES", 0)
    res = solve_route(route, p, OcpSettings())
    assert res.plan.converged and _fights(res.plan) >= 1


def test_control_caps_lower_only_the_capped_controls_upper_bounds(capped_descent,
                                                                  apart) -> None:
    _, p = capped_descent
    tr = apart.transcription
    x0 = np.array([p.initial.v_mps, p.initial.sof, p.initial.soc])
    lbx, ubx = variable_bounds(tr, x0, None)
    caps = np.full((tr.n_intervals, N_CONTROLS), np.inf)
    caps[3, 1] = 1e-3  # interval 3's motoring
    caps[5, 3] = 1e-3  # interval 5's brake
    lbc, ubc = variable_bounds(dataclasses.replace(tr, control_caps=caps), x0, None)
    assert np.array_equal(lbc, lbx)
    changed = np.flatnonzero(ubc != ubx)
    n0 = ubx.size - tr.n_intervals * tr.n_w
    assert list(changed) == [n0 + 3 * tr.n_w + 1, n0 + 5 * tr.n_w + 3]
    us = tr.scaling.control
    assert ubc[changed[0]] == pytest.approx(1e-3 / us[1])
    assert ubc[changed[1]] == pytest.approx(1e-3 / us[3])
