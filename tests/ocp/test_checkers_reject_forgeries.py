"""The checkers can fail: an NLP plan passes them, and the same plan with one column forged
(a faster time, a fresher rider, more rider power, more speed, more motor) does not. And a
closed-form case: on a flat, windless road with a battery too small to matter the optimal
speed is the steady speed of the power balance."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest
from scipy.optimize import brentq

from ebike_ocp.checks.reintegration import constraint_report, integrate_plan
from ebike_ocp.mesh import Road
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.table import make_plan_table
from ebike_ocp.routes import Route

# What the checks must show for a plan to pass: the bounds of tests/ocp/test_solve.py, and a
# speed bound. The NLP plan of the climb at dx 125 m, refined where its ride showed a defect
# (docs/model.md), shows 0.04 % time, 0.0004 SOF, 0.0001 SOC and 0.06 m/s speed error against
# the RK4 re-integration (0.29 %, 0.003 and 0.40 m/s on the uniform mesh); the forgeries below
# show 3.0 % (time), 0.24 (SOF), 0.43 m/s (speed), 0.12 (SOC) and the force limit.
MAX_TIME_REL_ERROR = 0.001
MAX_SOF_ERROR = 0.02
MAX_SOC_ERROR = 0.02
MAX_SPEED_ERROR_MPS = 0.2


def verdict(plan: Plan, params: Params, road: Road) -> list[str]:
    """What the checkers find wrong with ``plan`` (empty: it passes)."""
    c = integrate_plan(plan, params, road=road, step_m=2.0)
    found = [k for k, e in constraint_report(plan, params).items() if e > 0.0]
    if c.travel_time_rel_error > MAX_TIME_REL_ERROR:
        found.append("travel time")
    if c.max_abs_sof_error > MAX_SOF_ERROR:
        found.append("SOF")
    if c.max_abs_soc_error > MAX_SOC_ERROR:
        found.append("SOC")
    if c.max_abs_v_error_mps > MAX_SPEED_ERROR_MPS:
        found.append("speed")
    return found


def forged(plan: Plan, params: Params, **columns: Callable[[np.ndarray], np.ndarray]) -> Plan:
    """``plan`` with some columns replaced, rebuilt so its derived columns agree (a careful
    forger's plan: pedal force, battery power follow the forged powers)."""
    t = plan.table
    col = {k: t[k].to_numpy(float) for k in ("distance_m", "elevation_m", "grade", "time_s",
                                             "v_mps", "sof", "soc", "p_rider_w", "p_em_w",
                                             "brake_n", "cadence_radps")}
    for name, f in columns.items():
        col[name] = f(col[name])
    return Plan(table=make_plan_table(**col, params=params), summary=dict(plan.summary))


@pytest.fixture(scope="module")
def climb_solution(climb_result):
    return climb_result.plan, climb_result.mesh.road()  # tests/ocp/conftest.py


def test_the_true_plan_passes(climb_solution, paper_params) -> None:
    plan, road = climb_solution
    assert verdict(plan, paper_params, road) == []


@pytest.mark.parametrize(
    "forgery, expected",
    [
        ({"time_s": lambda x: 0.97 * x}, {"travel time"}),
        ({"sof": lambda x: 0.7 * x}, {"SOF"}),
        ({"p_rider_w": lambda x: 1.05 * x},
         {"F_rider <= F_max (N)", "0 <= P_rider <= P_rider_max (W)", "travel time"}),
        ({"v_mps": lambda x: 1.03 * x}, {"speed", "speed <= v_max (m/s)"}),
        ({"p_em_w": lambda x: x + 60.0}, {"SOC", "P_gen_max <= P_EM <= P_mot_max (W)"}),
    ],
    ids=["time -3 %", "SOF x0.7", "rider power x1.05", "speed x1.03", "motor +60 W"],
)
def test_a_forged_plan_is_rejected(climb_solution, paper_params, forgery, expected) -> None:
    plan, road = climb_solution
    found = verdict(forged(plan, paper_params, **forgery), paper_params, road)
    assert expected <= set(found), found


def test_flat_road_steady_speed_is_the_power_balance() -> None:
    # A rider whose power limit (300 W) is well below what he can sustain (494 W at 90 rpm),
    # so fatigue never binds; a battery of 0.001 Ah (94 J) that cannot matter over 10 km.
    p = dataclasses.replace(Params(), name="flat-closed-form").replace(
        rider={"p_max_w": 300.0}, battery={"capacity_ah": 0.001})
    route = Route.from_profile([0.0, 10_000.0], [50.0, 50.0], name="flat-10k", step_m=25.0)
    res = solve_route(route, p, OcpSettings(dx_m=125.0))
    assert res.plan.summary["status"] == "locally_optimal"
    # eta_g P = (0.5 rho Cd A v^2 + m g mu) v
    k = 0.5 * 1.2 * 0.9 * 0.4
    m_g_mu = (81.6 + 19.0) * 9.81 * 0.0032
    v_ss = brentq(lambda v: (k * v * v + m_g_mu) * v - 0.95 * 300.0, 1.0, 30.0)
    t = res.plan.table
    x = t["distance_m"].to_numpy(float)
    middle = (x > 2_000.0) & (x < 9_000.0)
    assert t["v_mps"][middle].to_numpy() == pytest.approx(v_ss, rel=2e-3)
    assert t["p_rider_w"][middle].to_numpy() == pytest.approx(300.0, rel=1e-4)
    # the time: 10 km at v_ss plus what the start from 5 m/s costs (a few seconds)
    assert 10_000.0 / v_ss < res.plan.travel_time_s < 10_000.0 / v_ss + 15.0
