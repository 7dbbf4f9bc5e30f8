"""Property-based tests of the simulator over random short routes, parameters and strategies."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ebike_ocp.checks.reintegration import constraint_report
from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim import (
    AggressiveStrategy,
    ConservativeStrategy,
    EvenConfig,
    EvenPacingStrategy,
    SimSettings,
    energy_account,
    simulate,
)


@st.composite
def routes(draw):
    n = draw(st.integers(2, 6))
    seg = draw(st.lists(st.floats(200.0, 1200.0), min_size=n, max_size=n))
    grades = draw(st.lists(st.floats(-0.15, 0.15), min_size=n, max_size=n))
    x = np.concatenate([[0.0], np.cumsum(seg)])
    z = np.concatenate([[0.0], np.cumsum(np.array(seg) * np.array(grades))])
    heading = draw(st.lists(st.floats(0.0, 2 * math.pi), min_size=n + 1, max_size=n + 1))
    return Route.from_profile(x, z, heading_rad=heading, step_m=10.0)


@st.composite
def params(draw):
    return Params().replace(
        rider={"mass_kg": draw(st.floats(50.0, 110.0)), "p_max_w": draw(st.floats(200.0, 600.0))},
        battery={"capacity_ah": draw(st.floats(0.2, 12.0))},
        drivetrain={"preferred_cadence_radps": draw(st.floats(6.0, 11.0))},
        environment={"wind_speed_mps": draw(st.floats(0.0, 6.0)),
                     "wind_from_deg": draw(st.floats(0.0, 359.0))},
        initial={"v_mps": draw(st.floats(1.0, 14.0)), "sof": draw(st.floats(0.0, 1.0)),
                 "soc": draw(st.floats(0.0, 1.0))},
    )


STRATEGIES = st.sampled_from(["aggressive", "conservative", "even", "even-no-regen"])


def make(name, assist):
    if name == "aggressive":
        return AggressiveStrategy()
    if name == "conservative":
        return ConservativeStrategy()
    return EvenPacingStrategy(EvenConfig(p_assist_w=assist, regen_at_limit=name == "even"))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(routes(), params(), STRATEGIES, st.floats(0.0, 800.0), st.sampled_from(["gears", "smooth"]))
def test_simulator_invariants(route, p, name, assist, drivetrain):
    res = simulate(route, p, make(name, assist), SimSettings(drivetrain=drivetrain,
                                                             max_stall_s=900.0))
    t, log = res.plan.table, res.log
    assert np.all(np.isfinite(t.to_numpy(float)))
    assert np.all(np.isfinite(log.drop(columns=["mode"]).to_numpy(float)))
    for col in ("sof", "soc"):
        assert t[col].between(0.0, 1.0).all() and log[col].between(0.0, 1.0).all()
    assert np.all(np.diff(log["time_s"]) > 0)
    assert np.all(np.diff(t["time_s"]) > 0)
    assert np.all(np.diff(log["distance_m"]) >= 0)
    assert (log["v_mps"] >= 0).all()
    report = constraint_report(res.plan, p)
    assert not any(report.values()), report
    acct = energy_account(log, p, soc_final=res.plan.summary["final_soc"])
    assert acct.battery_residual_rel < 1e-6
    assert res.plan.summary["energy_residual_rel"] == acct.battery_residual_rel
    assert res.plan.summary["status"] in ("finished", "did not finish")
