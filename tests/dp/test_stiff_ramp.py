"""The DP's ride in distance at walking pace on a steep ramp: dv/dx = a / v is stiff there,
and one RK4 step over a 10 m road cell blew up (mt-tam-climb's 19 % ramp at km 1.74, the
bicycle without a motor: 2.4 m/s -> 14 m/s, the cap's limiter taking it for a braked
overspeed). dp.transitions.integrate_segment halves such steps
(model.integrate.halving_rk4_distance_step)."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp.transitions import integrate_segment
from ebike_ocp.model import rider_model
from ebike_ocp.model.drivetrain import CADENCE_MODELS
from ebike_ocp.model.integrate import rk4_distance_step
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider

SMOOTH = CADENCE_MODELS["smooth"]


@pytest.fixture(scope="module")
def bare() -> Params:
    return load_rider("trained-amateur").apply(Params()).replace(
        motor={"p_motoring_max_w": 0.0, "p_regen_max_w": 0.0})


def test_one_plain_step_blows_up_on_the_ramp(bare: Params) -> None:
    y0 = np.array([[0.0], [2.92], [0.03], [1.0]])
    y = rk4_distance_step(y0, 10.0, 300.0, 0.0, 0.0, 0.19, 0.0, SMOOTH, bare,
                          rider_model(bare), fade_assist=True)
    assert not (1.0 < y[1, 0] < 2.92)  # what the halving is for


def test_a_slow_ramp_cell_rides_to_the_steady_speed(bare: Params) -> None:
    y0 = np.array([0.0, 2.92, 0.03, 1.0])
    y, work = integrate_segment(y0, 300.0, [0.0], [0.0], [0.19], [0.0], [10.0], SMOOTH, bare,
                                v_cap_mps=bare.limits.v_max_mps)
    fine = integrate_segment(y0, 300.0, [0.0], [0.0], [0.19] * 200, [0.0] * 200, [0.05] * 200,
                             SMOOTH, bare)
    assert work[0] == 0.0  # nothing for the limiter to brake
    assert 1.0 < y[1, 0] < 2.92  # slowing towards his steady speed on the ramp (~1.6 m/s)
    # within 0.5 % of 200 steps of 5 cm (the halved steps near the steady speed are stable
    # but still stiff: 1.637 against 1.630 m/s), the time within 0.05 %
    assert y[1, 0] == pytest.approx(fine[1, 0], rel=6e-3)
    assert y[0, 0] == pytest.approx(fine[0, 0], rel=5e-4)
