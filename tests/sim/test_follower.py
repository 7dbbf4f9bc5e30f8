"""Riding an NLP plan in the simulator reproduces its travel time."""

from __future__ import annotations

import pytest

from ebike_ocp.checks.reintegration import constraint_report
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.sim import PlanFollower, SimSettings, energy_account, simulate


@pytest.fixture(scope="module")
def nlp_plan(climb_route):
    return solve_route(climb_route, Params(), OcpSettings(dx_m=125.0)).plan


@pytest.mark.parametrize("drivetrain", ["smooth", "gears"])
def test_follower_reproduces_nlp_travel_time(climb_route, nlp_plan, drivetrain):
    """On the terrain the plan was solved on (the route on its 125 m mesh) within 1 %."""
    p = Params()
    mesh_route = climb_route.resample(125.0)
    res = simulate(mesh_route, p, PlanFollower(nlp_plan), SimSettings(drivetrain=drivetrain))
    assert res.finished
    assert res.plan.travel_time_s == pytest.approx(nlp_plan.travel_time_s, rel=0.01)
    assert not any(constraint_report(res.plan, p).values())


def test_follower_on_the_full_resolution_route(climb_route, nlp_plan):
    """On the 10 m route the plan never saw, it still finishes within a few per cent."""
    res = simulate(climb_route, Params(), PlanFollower(nlp_plan), SimSettings())
    assert res.finished
    assert res.plan.travel_time_s == pytest.approx(nlp_plan.travel_time_s, rel=0.03)


def test_nlp_plan_energy_account(nlp_plan):
    acct = energy_account(nlp_plan, Params())
    assert acct.battery_residual_rel < 1e-4


def test_follower_rejects_a_plan_for_another_route(nlp_plan):
    from ebike_ocp.errors import InputError
    from ebike_ocp.routes import Route

    other = Route.from_profile([0.0, 5000.0], [0.0, 0.0])
    with pytest.raises(InputError):
        simulate(other, Params(), PlanFollower(nlp_plan), SimSettings())
