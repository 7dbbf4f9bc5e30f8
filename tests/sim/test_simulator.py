"""The simulator: physics against closed forms, stops, limits, energy accounting."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from ebike_ocp.checks.reintegration import constraint_report
from ebike_ocp.errors import InputError
from ebike_ocp.model import cadence_radps, resistance_force_n, smooth_cadence_radps
from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim import (
    CadenceTable,
    Command,
    EvenConfig,
    EvenPacingStrategy,
    SimSettings,
    energy_account,
    simulate,
)


class Constant:
    """Rider power and motor power held constant."""

    name = "constant"
    sees_route = False

    def __init__(self, p_rider=0.0, p_em=0.0, f_rider=None, brake=0.0):
        self.cmd = Command(p_rider_w=None if f_rider is not None else p_rider,
                           f_rider_n=f_rider, p_em_w=p_em, brake_n=brake)

    def reset(self, ctx):
        pass

    def control(self, obs):
        return self.cmd


def test_cadence_table_matches_the_model():
    p = Params()
    v = np.linspace(0.2, 16.0, 400)
    gears = CadenceTable(p, "gears")
    smooth = CadenceTable(p, "smooth")
    assert np.allclose([gears.cadence(x) for x in v], cadence_radps(v, p), rtol=1e-12)
    assert np.allclose([smooth.cadence(x) for x in v], smooth_cadence_radps(v, p), atol=1e-5)
    with pytest.raises(InputError):
        CadenceTable(p, "belt")


@pytest.mark.parametrize("power", [150.0, 300.0, 450.0])
def test_flat_steady_speed_matches_power_balance(flat, power):
    p = Params()
    res = simulate(flat, p, Constant(p_rider=power), SimSettings(drivetrain="smooth"))
    eta = p.bike.drivetrain_efficiency
    v_ss = brentq(lambda v: eta * power - float(resistance_force_n(v, 0.0, 0.0, p)) * v, 0.5, 30)
    assert res.plan.table["v_mps"].iloc[-1] == pytest.approx(v_ss, rel=2e-3)


def test_motor_only_steady_speed(flat):
    p = Params()
    res = simulate(flat, p, Constant(p_em=300.0), SimSettings())
    v_ss = brentq(lambda v: 300.0 - float(resistance_force_n(v, 0.0, 0.0, p)) * v, 0.5, 30)
    assert res.plan.table["v_mps"].iloc[-1] == pytest.approx(v_ss, rel=2e-3)


def test_coasting_to_a_stop_then_did_not_finish(flat):
    p = Params()
    res = simulate(flat, p, Constant(), SimSettings(max_stall_s=60.0))
    s = res.plan.summary
    assert s["status"] == "did not finish"
    assert s["stops"] == 1
    assert s["rest_time_s"] >= 60.0
    assert s["distance_m"] < flat.total_distance_m


def test_start_from_rest_with_a_pedal_force():
    p = Params().replace(initial={"v_mps": 1.0})
    route = Route.from_profile([0.0, 500.0], [0.0, 0.0], step_m=10.0)
    # stop first with the brake, then a strategy that pushes the pedals from zero speed
    res = simulate(route, p, Constant(f_rider=250.0), SimSettings())
    assert res.finished
    assert res.plan.table["v_mps"].iloc[-1] > 5.0


def test_speed_limit_enforced_on_a_descent():
    p = Params()
    route = Route.from_profile([0.0, 3000.0], [300.0, 0.0], step_m=10.0)
    res = simulate(route, p, Constant(p_rider=400.0, p_em=800.0), SimSettings())
    assert res.plan.table["v_mps"].max() <= p.limits.v_max_mps + 1e-9
    assert res.counters["speed_limit_brake_steps"] > 0
    assert res.plan.summary["energy_wh"]["brake_wh"] > 0
    assert not any(constraint_report(res.plan, p).values())


def test_clipping_is_counted(flat):
    p = Params()
    res = simulate(flat, p, Constant(p_rider=900.0, p_em=1500.0), SimSettings())
    c = res.counters
    assert c["rider_power_clipped_steps"] > 0
    assert c["motor_clipped_steps"] == c["steps"]
    assert res.plan.table["p_rider_w"].max() <= p.rider.p_max_w + 1e-6
    assert res.plan.table["p_em_w"].max() <= p.motor.p_motoring_max_w + 1e-6


def test_battery_empties_exactly_and_motor_stops():
    p = Params().replace(battery={"capacity_ah": 0.5})
    route = Route.from_profile([0.0, 8000.0], [0.0, 0.0], step_m=10.0)
    res = simulate(route, p, Constant(p_rider=200.0, p_em=600.0), SimSettings())
    soc = res.plan.table["soc"]
    assert soc.min() == pytest.approx(0.0, abs=1e-12) and soc.iloc[-1] < 1e-12
    assert res.counters["battery_limited_steps"] >= 1
    assert res.counters["motor_clipped_steps"] > 0


def test_energy_accounted(hill):
    p = Params()
    strat = EvenPacingStrategy(EvenConfig(p_assist_w=250.0))
    res = simulate(hill, p, strat, SimSettings())
    s = res.plan.summary
    acct = energy_account(res.log, p, soc_final=s["final_soc"])
    assert acct.battery_residual_rel < 1e-6
    assert acct.battery_terminal_wh == pytest.approx(s["battery_energy_wh"], rel=1e-9)
    assert acct.rider_work_wh == pytest.approx(s["rider_work_wh"], rel=1e-9)
    # the coarse (plan-table) account agrees with the step account to a few per cent
    coarse = energy_account(res.plan, p)
    assert coarse.battery_terminal_wh == pytest.approx(acct.battery_terminal_wh, rel=0.05)
    # mechanical balance: rider at the wheel + motor = resistance + brake + kinetic energy gain
    e = s["energy_wh"]
    v0, v1 = p.initial.v_mps, res.plan.table["v_mps"].iloc[-1]
    d_ke_wh = 0.5 * p.total_mass_kg * (v1**2 - v0**2) / 3600
    supplied = p.bike.drivetrain_efficiency * e["rider_work_wh"] + e["motor_work_wh"]
    spent = e["resistance_wh"] + e["brake_wh"] + d_ke_wh
    assert supplied == pytest.approx(spent, rel=5e-3)


def test_rows_on_the_distance_grid(hill):
    res = simulate(hill, Params(), EvenPacingStrategy(EvenConfig(p_assist_w=100.0)),
                   SimSettings(sample_m=100.0))
    d = res.plan.table["distance_m"].to_numpy()
    assert np.allclose(np.diff(d), 100.0)
    assert d[-1] == pytest.approx(hill.total_distance_m)


def test_bad_settings():
    with pytest.raises(InputError):
        SimSettings(dt_s=0.0)
    with pytest.raises(InputError):
        SimSettings(drivetrain="chain")
