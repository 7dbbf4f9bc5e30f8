"""The issue's must-show figures on the bundled century (slow: run with ``-m slow``)."""

from __future__ import annotations

import pytest

from ebike_ocp.checks.reintegration import constraint_report, integrate_plan
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.routes import load_route

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def century():
    return load_route("mt-tam-century")


def test_century_plan_is_physically_honest(century) -> None:
    p = Params()
    res = solve_route(century, p, OcpSettings(dx_m=125.0))
    assert res.plan.summary["status"] == "locally_optimal"
    check = integrate_plan(res.plan, p, road=res.mesh.road(), step_m=2.0)
    assert check.travel_time_rel_error < 0.005
    assert check.max_abs_soc_error < 0.02 and check.max_abs_sof_error < 0.02
    assert all(v == 0.0 for v in constraint_report(res.plan, p).values())


def test_halving_dx_changes_travel_time_by_less_than_0_3_percent(century) -> None:
    p = Params()
    t125 = solve_route(century, p, OcpSettings(dx_m=125.0)).plan.travel_time_s
    t62 = solve_route(century, p, OcpSettings(dx_m=62.5)).plan.travel_time_s
    assert abs(t62 / t125 - 1.0) < 0.003
