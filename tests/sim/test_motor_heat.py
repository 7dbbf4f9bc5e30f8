"""The simulator rides the motor's heat (issue 23, item 4): the windings' temperature as a
state, and the drive's linear derate from 75 to 85 degC on its power."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.optimize import brentq

from ebike_ocp.model.motor_thermal import derate_factor, steady_temperature_c, thermal_of
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.sim import Command, SimSettings, simulate

from .conftest import hill_route


class FullAssist:
    """The rider at a steady power asking the motor for all it has."""

    name = "full-assist"
    sees_route = False

    def __init__(self, p_rider: float, p_em: float) -> None:
        self.cmd = Command(p_rider_w=p_rider, p_em_w=p_em)

    def reset(self, ctx: Any) -> None:
        pass

    def control(self, obs: Any) -> Command:
        return self.cmd


def test_sustained_assist_above_the_rating_derates_to_the_thermal_equilibrium() -> None:
    p = with_ebike(Params(), "eu-pedelec")  # 250 W rated, 570 W peak
    m, th = p.motor, thermal_of(p.motor)
    # 10 % for 15 km (flat 15 km either side): about an hour at ~15 km/h, below the cut-off
    route = hill_route(length_m=45000.0, rise_m=1500.0)
    res = simulate(route, p, FullAssist(220.0, m.p_motoring_max_w), SimSettings(dt_s=1.0))
    t = res.plan.table
    temp, pem = t["motor_temp_c"].to_numpy(), t["p_em_w"].to_numpy()
    assert res.counters["motor_derated_steps"] > 0
    assert temp.max() > th.derate_start_c and temp.max() < th.cutoff_c
    # every row within what the drive allows at its temperature
    assert np.all(pem <= m.p_motoring_max_w * derate_factor(temp, th) + 1e-6)
    # at the end of the climb it sits where the derated power's own steady temperature is its
    # temperature: T = T_amb + dT_r (P(T) / P_rated)^2 with P(T) = P_peak (T_cut - T) / 10
    def gap(x: float) -> float:
        return float(steady_temperature_c(m.p_motoring_max_w * derate_factor(x, th),
                                          m.p_rated_w, th)) - x
    t_eq = brentq(gap, th.derate_start_c, th.cutoff_c)
    on_climb = (t["distance_m"] > 15000.0) & (t["distance_m"] < 29500.0)
    assert temp[on_climb.to_numpy()][-1] == pytest.approx(t_eq, abs=0.3)
    summary = res.plan.summary
    assert "motor_heat_how" in summary and "simulator" in summary["motor_heat_how"]


def test_a_motor_at_its_rating_never_derates() -> None:
    p = Params()  # the paper's 800 W motor, rated 800 W
    route = hill_route(length_m=6000.0, rise_m=400.0)
    res = simulate(route, p, FullAssist(200.0, 800.0), SimSettings(dt_s=1.0))
    assert res.counters["motor_derated_steps"] == 0
    assert res.plan.table["motor_temp_c"].max() <= thermal_of(p.motor).derate_start_c
