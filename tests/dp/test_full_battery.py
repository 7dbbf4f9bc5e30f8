"""No regeneration past a full battery (the DP): the drive regenerates what fills it and the
brake takes the rest, in the candidates, the forward ride and the backward kernel alike. A
drive that regenerates but cannot assist (``p_motoring_max_w`` 0) starts full and stays
full: its DP found no feasible ride (every rider power above the power needed charged past
full, every one below it needed the motor), now it rides as the bicycle without a motor."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.dp.transitions import battery_split, motor_split, regen_to_fill_w, soc_change
from ebike_ocp.model import (
    battery_current_a,
    battery_power_for_current_w,
    battery_power_w,
    wheel_power_for_battery_w,
)
from ebike_ocp.params import Params
from ebike_ocp.routes import Route

COARSE = {"dv_mps": 0.88, "dsof": 0.084, "dsoc": 0.048}


@given(st.floats(-3000.0, 3000.0))
def test_the_wheel_power_of_a_battery_power_inverts_it(p_em_w: float) -> None:
    p = Params()
    assert wheel_power_for_battery_w(battery_power_w(p_em_w, p), p) == pytest.approx(
        p_em_w, abs=1e-9)


@given(st.floats(-200.0, 100.0))
def test_the_power_of_a_current_inverts_eq_6(i_a: float) -> None:
    p = Params()
    assert battery_current_a(battery_power_for_current_w(i_a, p), p) == pytest.approx(
        i_a, abs=1e-7)


@given(st.floats(0.0, 1.0), st.floats(0.5, 60.0))
def test_the_regen_that_fills_the_battery_fills_it_exactly(soc0: float, dt_s: float) -> None:
    p = Params()
    p_fill = regen_to_fill_w(soc0, dt_s, p)
    assert p_fill <= 0.0
    assert soc0 + soc_change(p_fill, dt_s, p) == pytest.approx(1.0, abs=1e-9)


def test_a_full_battery_takes_no_charge_the_brake_does() -> None:
    p = Params()
    p_wheel = np.array([-600.0, -600.0, 100.0, 100.0])  # a descent, the flat
    p_rider = np.array([0.0, 0.0, 300.0, 300.0])  # the rider's surplus on the flat charges
    soc0 = np.array([1.0, 0.5, 1.0, 0.9999])
    raw, raw_brake, _ = motor_split(p_wheel, p_rider, p)
    p_em, brake, ok = battery_split(p_wheel, p_rider, soc0, 10.0, p)
    assert np.all(ok) and np.all(raw < 0.0) and np.all(raw_brake == 0.0)
    assert p_em[0] == 0.0 and p_em[2] == 0.0  # full: nothing regenerated
    assert p_em[1] == raw[1] and brake[1] == 0.0  # room for it: all of it regenerated
    assert raw[3] < p_em[3] < 0.0  # room for a little: that much
    assert soc0[3] + soc_change(p_em[3], 10.0, p) == pytest.approx(1.0, abs=1e-9)
    # the power balance holds: what the motor does not take the brake does
    assert np.allclose(p_em - brake, raw - raw_brake)
    assert np.all(brake >= 0.0) and brake[0] == pytest.approx(-raw[0])


@pytest.fixture(scope="module")
def regen_only() -> Params:
    return Params().replace(motor={"p_motoring_max_w": 0.0})


def test_a_drive_that_only_regenerates_rides_as_a_bicycle(hilly: Route,
                                                          regen_only: Params) -> None:
    res = solve_route_dp(hilly, regen_only, DPSettings(**COARSE))
    bare = solve_route_dp(hilly, Params().replace(
        motor={"p_motoring_max_w": 0.0, "p_regen_max_w": 0.0}), DPSettings(**COARSE))
    soc = res.plan.column("soc")
    assert np.all(soc <= 1.0 + 1e-9) and soc[-1] == pytest.approx(1.0, abs=1e-6)
    assert np.all(res.plan.column("p_em_w") <= 1e-9)  # it cannot assist
    # the same ride: full from the start, the regenerator can store nothing
    assert res.plan.travel_time_s == pytest.approx(bare.plan.travel_time_s, rel=2e-3)


def test_a_nearly_full_battery_is_filled_on_the_descent_and_no_further(hilly: Route,
                                                                regen_only: Params) -> None:
    p = regen_only.replace(initial={"soc": 0.99})
    res = solve_route_dp(hilly, p, DPSettings(**COARSE))
    soc = res.plan.column("soc")
    assert soc.max() <= 1.0 + 1e-9 and soc[-1] > 0.99 + 1e-4  # the descent charged it
