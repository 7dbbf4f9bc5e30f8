"""The conservative strategy: its scaling curves (Fig. 4, guessed) and Eqs. 9-12."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.model import rider_ground_force_n
from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim import (
    ConservativeConfig,
    ConservativeStrategy,
    Curve,
    Observation,
    SimSettings,
    simulate,
)
from ebike_ocp.sim.cadence_table import CadenceTable
from ebike_ocp.sim.strategy import StrategyContext

CFG = ConservativeConfig()


@pytest.mark.parametrize(
    ("x", "c_sof", "c_mot", "c_gen"),
    [
        (0.0, 0.9, 0.0, 1.0),
        (0.1, 0.85, 0.2, 0.975),
        (0.5, 0.575, 0.8, 0.8),
        (0.8, 0.35, 0.95, 0.4),
        (1.0, 0.2, 1.0, 0.0),
    ],
)
def test_default_curves_pinned(x, c_sof, c_mot, c_gen):
    assert CFG.c_sof(x) == pytest.approx(c_sof)
    assert CFG.c_mot(x) == pytest.approx(c_mot)
    assert CFG.c_gen(x) == pytest.approx(c_gen)


def test_curve_shapes_as_the_paper_says():
    xs = np.linspace(0, 1, 101)
    assert np.all(np.diff([CFG.c_sof(x) for x in xs]) <= 0)  # C_SOF falls with SOF
    assert np.all(np.diff([CFG.c_mot(x) for x in xs]) >= 0)  # C_mot rises with SOC
    assert np.all(np.diff([CFG.c_gen(x) for x in xs]) <= 0)  # C_gen falls with SOC


def test_curve_holds_ends_and_validates():
    c = Curve((0.2, 0.8), (0.5, 1.0))
    assert c(-1.0) == 0.5 and c(2.0) == 1.0 and c(0.5) == pytest.approx(0.75)
    with pytest.raises(InputError):
        Curve((0.0, 0.0), (0.1, 0.2))
    with pytest.raises(InputError):
        Curve((0.0, 1.0), (0.1, 1.2))


def _strategy(p: Params) -> ConservativeStrategy:
    s = ConservativeStrategy()
    s.reset(StrategyContext(p, 1000.0, 0.5, CadenceTable(p, "gears")))
    return s


def _obs(p: Params, v: float, sof: float, soc: float, grade: float) -> Observation:
    cad = CadenceTable(p, "gears")
    from ebike_ocp.model import dynamic_force_limit_n

    om = cad.cadence(v)
    return Observation(0.0, 0.0, v, sof, soc, grade, 0.0, om, cad.gear_ratio(v),
                       float(dynamic_force_limit_n(sof, om, p.rider)))


def test_motoring_split_eq_10_11():
    p = Params()
    s = _strategy(p)
    obs = _obs(p, 8.0, 0.3, 0.5, 0.06)
    f_rider, p_em = s.split(obs)
    assert f_rider == pytest.approx(CFG.c_sof(0.3) * obs.f_max_n)  # Eq. 10
    demand = s.demand_force_n(obs)
    ground = rider_ground_force_n(f_rider, obs.gear_ratio, p)
    expected = min(CFG.c_mot(0.5) * p.motor.p_motoring_max_w / 8.0, demand - ground)
    assert p_em == pytest.approx(expected * 8.0)  # Eq. 11


def test_regenerating_split_eq_12():
    p = Params()
    s = _strategy(p)
    obs = _obs(p, 14.0, 0.3, 0.5, -0.08)
    f_rider, p_em = s.split(obs)
    demand = s.demand_force_n(obs)
    assert demand < 0 and f_rider == 0.0
    assert p_em == pytest.approx(max(-CFG.c_gen(0.5) * p.motor.p_regen_max_w / 14.0, demand) * 14)


def test_stops_and_rests_two_minutes_on_a_wall():
    """Empty battery, 25 % wall: the rider cannot keep moving, stops, rests 120 s, goes on."""
    p = Params().replace(initial={"soc": 0.0, "v_mps": 3.0})
    x = [0.0, 300.0, 400.0, 1500.0]
    z = [0.0, 0.0, 25.0, 25.0]
    route = Route.from_profile(x, z, name="wall", step_m=5.0)
    res = simulate(route, p, ConservativeStrategy(), SimSettings())
    s = res.plan.summary
    assert s["status"] == "finished"
    assert s["stops"] >= 1
    assert s["rest_time_s"] >= 115.0 * s["stops"]
    rest_rows = res.log[res.log["mode"] == "rest"]
    assert rest_rows["dt_s"].sum() == pytest.approx(120.0 * round(rest_rows["dt_s"].sum() / 120),
                                                    abs=1.0)
    assert res.log["v_mps"].min() == 0.0


def test_cp_rider_on_a_wall_from_standstill_finite_force_and_finishes():
    """The critical-power rider stopped on a 25 % wall with an empty battery: its pedal force at
    zero cadence is the torque-cadence peak (finite), and the ride goes on (before, an infinite
    force made the strategy's command NaN and the simulator crashed)."""
    from ebike_ocp.model import rider_model
    from ebike_ocp.params.riders import get_rider_preset

    p = get_rider_preset("trained-amateur").apply(Params()).replace(
        initial={"soc": 0.0, "v_mps": 3.0})
    model = rider_model(p)
    f0 = model.max_pedal_force_n(0.0, 0.0)
    r = p.rider
    assert f0 == pytest.approx(4 * r.p_max_w / (p.bike.crank_length_m * r.max_cadence_radps))
    assert np.isfinite(model.max_pedal_force_n(np.array([0.0, 0.5]), np.array([0.0, 0.0]))).all()
    # At a riding cadence the power limit, not the peak force, binds.
    cad = p.drivetrain.preferred_cadence_radps
    assert model.max_pedal_force_n(0.0, cad) == pytest.approx(
        model.max_crank_power_w(0.0, cad) / (p.bike.crank_length_m * cad))
    route = Route.from_profile([0.0, 300.0, 400.0, 1500.0], [0.0, 0.0, 25.0, 25.0],
                               name="wall", step_m=5.0)
    res = simulate(route, p, ConservativeStrategy(), SimSettings())
    assert res.plan.summary["status"] == "finished"
    assert np.isfinite(res.log["f_rider_n"]).all()
