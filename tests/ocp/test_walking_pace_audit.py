"""The audit between rows and the independent re-integration at walking pace on a steep
ramp: dv/dx = P / (m v^2) - F / (m v) is stiff there, and the audit's 4 m RK4 steps ended
the trained amateur's interval at 1.5 m/s and 300 W on a 19 % ramp 0.09 m/s off rides in
short steps (mt-tam-climb without a motor: the audit's end-speed figure judges 0.014 m/s).
Both now shorten their steps to ``model.integrate.stable_step_m`` there."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.checks.reintegration import integrate_plan
from ebike_ocp.mesh import Road
from ebike_ocp.model import rider_model
from ebike_ocp.model.drivetrain import CADENCE_MODELS
from ebike_ocp.model.integrate import rk4_distance_step, stable_step_m
from ebike_ocp.ocp.refine import AUDIT_STEP_M, ride_intervals
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.table import make_plan_table

SMOOTH = CADENCE_MODELS["smooth"]
RAMP, LENGTH_M, V0_MPS, P_RIDER_W = 0.19, 20.0, 2.0, 250.0


@pytest.fixture(scope="module")
def bare() -> Params:
    return load_rider("trained-amateur").apply(Params()).replace(
        motor={"p_motoring_max_w": 0.0, "p_regen_max_w": 0.0})


def ride(p: Params, steps: int) -> np.ndarray:
    """The ramp ridden from V0_MPS at P_RIDER_W in ``steps`` equal RK4 steps: (t, v, SOF, SOC)."""
    y = np.array([0.0, V0_MPS, 0.3, 1.0])
    for _ in range(steps):
        y = rk4_distance_step(y, LENGTH_M / steps, P_RIDER_W, 0.0, 0.0, RAMP, 0.0, SMOOTH, p,
                              rider_model(p))
    return y


def ramp_plan(p: Params) -> tuple[Plan, Road]:
    """One 20 m interval on the ramp, its end the fine ride's: a plan a correct audit passes."""
    end = ride(p, 400)
    two = np.ones(2)
    table = make_plan_table(
        distance_m=np.array([0.0, LENGTH_M]), elevation_m=np.array([0.0, RAMP * LENGTH_M]),
        grade=RAMP * two, time_s=np.array([0.0, end[0]]), v_mps=np.array([V0_MPS, end[1]]),
        sof=np.array([0.3, end[2]]), soc=two, p_rider_w=P_RIDER_W * two, p_em_w=0.0 * two,
        brake_n=0.0 * two, cadence_radps=SMOOTH(np.array([V0_MPS, end[1]]), p), params=p)
    plan = Plan(table=table, summary={"travel_time_s": float(end[0]),
                                      "drivetrain_model": "smooth"})
    return plan, Road(np.array([0.0, LENGTH_M]), np.array([RAMP]), np.array([0.0]))


def test_plain_audit_steps_are_off_at_walking_pace(bare: Params) -> None:
    # what the shorter steps are for: 4 m steps end far from the fine ride
    plain = ride(bare, int(LENGTH_M / AUDIT_STEP_M))
    assert abs(plain[1] - ride(bare, 400)[1]) > 0.05


def test_the_stable_step_is_short_at_walking_pace_and_long_at_speed(bare: Params) -> None:
    fine_end = ride(bare, 400)[1]  # the rider slows towards his steady 1.35 m/s on the ramp
    slow, fast = stable_step_m(np.array([fine_end, 8.0]), P_RIDER_W, bare)
    assert 0.5 < slow < 2.0 < AUDIT_STEP_M < fast
    assert ride(bare, int(np.ceil(LENGTH_M / slow)))[1] == pytest.approx(fine_end, abs=2e-3)


def test_the_audit_rides_the_ramp_as_fine_steps_do(bare: Params) -> None:
    plan, road = ramp_plan(bare)
    rides = ride_intervals(plan, bare, road)
    assert rides.end_v_mps[0] == pytest.approx(plan.table["v_mps"].iloc[-1], abs=5e-3)


def test_the_reintegration_rides_the_ramp_as_fine_steps_do(bare: Params) -> None:
    plan, road = ramp_plan(bare)
    check = integrate_plan(plan, bare, road=road, step_m=AUDIT_STEP_M)
    assert check.max_abs_v_error_mps < 5e-3
    assert check.travel_time_rel_error < 1e-4
