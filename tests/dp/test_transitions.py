"""The segment model: exact SOF step, fatigue-limited power, time and power balance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebike_ocp.dp.transitions import (
    Cadences,
    fatigue_limited_power_w,
    motor_split,
    rider_step,
    segment_time_s,
    wheel_power_needed_w,
)
from ebike_ocp.model import (
    crank_power_w,
    dsof_dt_per_s,
    dynamic_force_limit_n,
    pedal_force_n,
    rider_model,
)
from ebike_ocp.model.drivetrain import CADENCE_MODELS

CAD = 9.0  # rad/s


def sof_after(sof0, force, dt, params, cadence=CAD):
    """The rider model's exact step for a constant pedal force at ``cadence``."""
    return rider_model(params).sof_after(sof0, crank_power_w(force, cadence, params), cadence,
                                         dt)


def test_fatigue_model_is_affine_in_sof(params):
    # sof_after relies on dSOF/dt being affine in SOF for a constant force.
    f = np.array([0.0, 150.0, 300.0, 450.0])
    r0, r1, rh = (dsof_dt_per_s(s, f, params.rider) for s in (0.0, 1.0, 0.37))
    assert np.allclose(rh, r0 + 0.37 * (r1 - r0), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("sof0, force", [(0.0, 300.0), (0.6, 100.0), (0.3, 0.0)])
def test_sof_after_matches_fine_integration(params, sof0, force):
    dt, n = 20.0, 4000
    s = sof0
    for _ in range(n):  # explicit Euler, tiny step
        s += dt / n * dsof_dt_per_s(s, force, params.rider)
    assert sof_after(sof0, force, dt, params) == pytest.approx(s, abs=1e-5)


def test_segment_time_exact_for_linear_speed():
    # v linear in x from 4 to 8 over 100 m: t = int dx / v = 100 ln 2 / 4
    assert segment_time_s(4.0, 8.0, 100.0) == pytest.approx(100 * np.log(2) / 4)
    assert segment_time_s(5.0, 5.0, 100.0) == pytest.approx(20.0)
    assert segment_time_s(5.0, 5.0 + 1e-9, 100.0) == pytest.approx(20.0)


def test_wheel_power_on_flat_at_constant_speed(params):
    from ebike_ocp.model import resistance_force_n

    v = 8.0
    dt = segment_time_s(v, v, 125.0)
    p = wheel_power_needed_w(v, v, dt, 0.0, 0.0, 125.0, params)
    assert p == pytest.approx(resistance_force_n(v, 0.0, 0.0, params) * v)


def test_motor_split_limits(params):
    p_em, brake, ok = motor_split(np.array([2000.0, 100.0, -2000.0]), 0.0, params)
    assert list(ok) == [False, True, True]
    assert p_em[2] == -params.motor.p_regen_max_w and brake[2] == pytest.approx(1200.0)
    assert brake[1] == 0.0


def test_fatigue_limited_power_is_feasible_and_tight(params):
    cad = CADENCE_MODELS["smooth"]
    v0, v1, dx = 6.0, 6.0, 125.0
    dt = segment_time_s(v0, v1, dx)
    c = Cadences.of(v0, v1, cad, params)
    sof0 = np.array([0.0, 0.5, 0.8, 0.95])
    p_fat = fatigue_limited_power_w(sof0, dt, c, params)
    _, ok = rider_step(p_fat, sof0, dt, c, params)
    assert ok.all()
    _, ok_more = rider_step(np.minimum(p_fat + 0.5, 1e9), sof0, dt, c, params)
    binding = p_fat < params.rider.p_max_w
    assert not ok_more[binding].any()
    # fresh rider at 90 rpm: 500 W is within the limit
    assert p_fat[0] == params.rider.p_max_w
    # the limit binds at the end of the segment
    sof1 = sof_after(sof0[2], pedal_force_n(p_fat[2], c.mid, params), dt, params, c.mid)
    f_end = pedal_force_n(p_fat[2], c.end, params)
    margin = dynamic_force_limit_n(sof1, c.end, params.rider) - f_end
    assert 0.0 <= margin < 0.5  # N


@pytest.mark.parametrize("rider", ["trained-amateur", "paper"])
def test_sustained_powers_are_each_cadences_own(rider):
    """One call for a rider whose sustainable power ignores the cadence (CP(t)): the same
    numbers, bit for bit, as one call per cadence; a force-fatigue rider's depend on it."""
    from ebike_ocp.dp.transitions import sustained_powers_w
    from ebike_ocp.model import rider_model
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import load_rider

    p = load_rider(rider).apply(Params())
    model = rider_model(p)
    cad = np.linspace(3.0, 12.0, 121)[:, None] * np.ones((1, 3))
    got = sustained_powers_w(cad, p, (0.0, 20.0), 5000.0)
    each = np.array([model.sustainable_power_w(c, 5000.0) for c in cad.ravel()]).reshape(cad.shape)
    want = np.clip(each[..., None] + np.array([0.0, 20.0]), 0.0, p.rider.p_max_w)
    assert got.shape == (121, 3, 2)
    assert np.array_equal(got, want)
    assert model.sustainable_power_uses_cadence == (np.ptp(each) > 0.0)


@pytest.fixture(scope="module")
def cp_rider_params():
    from ebike_ocp.cli.common import resolve_rider_params

    return resolve_rider_params(None, "trained-amateur")[0]


def _without_closed_form(monkeypatch, params):
    """The bisection the DP takes for a model without a closed form, on this rider."""
    monkeypatch.setattr(type(rider_model(params)), "step_power_limit_w",
                        lambda self, *a, **k: None)


@settings(max_examples=60, deadline=None)
@given(sof0=st.floats(0.0, 1.0), dt=st.floats(0.2, 120.0), v0=st.floats(1.0, 14.0),
       dv=st.floats(-1.5, 1.5), hours=st.floats(0.0, 24.0))
def test_the_critical_power_riders_closed_form_is_the_limits_root(cp_rider_params, sof0, dt, v0,
                                                                  dv, hours):
    """The critical-power rider's fatigue-limited power in closed form is feasible at both ends
    of the step, tight (a milliwatt more breaks the limit), and never below what the bisection
    finds, which it replaces (at most its 1/16,384 of P_max under it)."""
    p = cp_rider_params
    c = Cadences.of(v0, max(v0 + dv, 0.5), CADENCE_MODELS["smooth"], p)
    elapsed = hours * 3600.0
    p_fat = fatigue_limited_power_w(np.array([sof0]), dt, c, p, elapsed_s=elapsed)
    _, ok = rider_step(p_fat, sof0, dt, c, p, elapsed)
    assert ok.all()
    if p_fat[0] < p.rider.p_max_w:
        _, ok_more = rider_step(p_fat + 1e-3, sof0, dt, c, p, elapsed)
        assert not ok_more.any()
    with pytest.MonkeyPatch.context() as mp:
        _without_closed_form(mp, p)
        bisected = fatigue_limited_power_w(np.array([sof0]), dt, c, p, elapsed_s=elapsed)
    assert -2e-6 <= p_fat[0] - bisected[0] <= p.rider.p_max_w / 2**14 + 1e-9


def test_a_closed_form_that_misses_the_limit_is_bisected_instead(cp_rider_params, monkeypatch):
    """Where the model's closed form breaks the limit (here: 10 W too high everywhere), the DP
    falls back on the bisection, so the result still satisfies the limit."""
    p = cp_rider_params
    model_cls = type(rider_model(p))
    exact = model_cls.step_power_limit_w
    monkeypatch.setattr(model_cls, "step_power_limit_w",
                        lambda self, *a, **k: exact(self, *a, **k) + 10.0)
    c = Cadences.of(6.0, 6.5, CADENCE_MODELS["smooth"], p)
    sof0 = np.array([0.1, 0.5, 0.9])
    p_fat = fatigue_limited_power_w(sof0, 20.0, c, p, elapsed_s=3600.0)
    _, ok = rider_step(p_fat, sof0, 20.0, c, p, 3600.0)
    assert ok.all()
    root = exact(rider_model(p), sof0, 20.0, 3600.0)
    assert np.all((p_fat <= root + 1e-9) & (p_fat >= root - p.rider.p_max_w / 2**14))
