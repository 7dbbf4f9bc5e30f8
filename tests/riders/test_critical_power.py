"""The critical-power rider's equations: W' balance, available power, long-ride decline."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from ebike_ocp.model import critical_power as cpm
from ebike_ocp.params.cp_rider import CpRider
from ebike_ocp.params.riders import RIDER_PRESETS

NO_DECLINE = CpRider(cp_w=250.0, w_prime_j=20000.0, p_max_w=1000.0, decline_w=0.0,
                     late_decline_w=0.0, power_smoothing_w=0.5)
# An interval session: (seconds, watts).
SESSION = [(60, 350.0), (120, 150.0), (60, 450.0), (300, 200.0), (30, 250.0)]


def _hand_w_bal() -> list[float]:
    """W'bal after each block, by hand from Skiba et al. 2015 (CP 250 W, W' 20 kJ)."""
    w = 20000.0
    w = w - (350 - 250) * 60  # 14000 J: 60 s, 100 W above CP
    w = 20000.0 - (20000.0 - w) * np.exp(-(250 - 150) * 120 / 20000.0)  # recovery, tau 200 s
    assert w == pytest.approx(16707.13, abs=0.01)
    w = w - (450 - 250) * 60  # 12000 J above CP
    w = 20000.0 - (20000.0 - w) * np.exp(-(250 - 200) * 300 / 20000.0)  # tau 400 s
    w = w  # 30 s at CP: unchanged
    return [14000.0, 16707.13, 4707.13, 20000.0 - (20000.0 - 4707.13) * np.exp(-0.75), w]


def _session_series() -> tuple[np.ndarray, np.ndarray, list[int]]:
    power = np.concatenate([np.full(n, p) for n, p in SESSION])
    t = np.arange(power.size + 1, dtype=float)
    ends = list(np.cumsum([n for n, _ in SESSION]))
    return t, np.append(power, 0.0), ends


def test_w_balance_matches_hand_computed_interval_session() -> None:
    t, p, ends = _session_series()
    w = cpm.w_bal_series_j(t, p, NO_DECLINE)
    np.testing.assert_allclose(w[ends], _hand_w_bal(), atol=0.05)


def test_smooth_ode_follows_the_exact_w_balance() -> None:
    """The smooth dSOF/dt the NLP uses, integrated, stays within 0.5 % of W' of the exact one
    (and only on the side of more fatigue)."""
    t, p, ends = _session_series()

    def rhs(tt: float, y: np.ndarray) -> list[float]:
        i = min(int(tt), len(p) - 2)
        return [float(cpm.dsof_dt_per_s(y[0], p[i], tt, NO_DECLINE))]

    sol = solve_ivp(rhs, (0, t[-1]), [0.0], t_eval=np.array(ends, float), max_step=1.0,
                    rtol=1e-8, atol=1e-10)
    w_smooth = cpm.w_bal_from_sof(sol.y[0], NO_DECLINE)
    w_exact = np.array(_hand_w_bal())
    assert np.all(w_smooth <= w_exact + 1.0)
    assert np.max(np.abs(w_smooth - w_exact)) < 0.005 * 20000.0


def test_available_power_spans_p_max_to_cp() -> None:
    r = RIDER_PRESETS["trained-amateur"].cp
    assert float(cpm.available_power_w(0.0, 0.0, r)) == pytest.approx(r.p_max_w)
    assert float(cpm.available_power_w(1.0, 0.0, r)) == pytest.approx(r.cp_w)
    assert float(cpm.available_power_w(1.0, 4 * 3600.0, r)) < r.cp_w - 2 * r.decline_w


def test_all_out_effort_traces_the_power_duration_curve() -> None:
    """Riding at the available power from fresh, the mean power over the first T seconds is
    the model's power-duration curve (the dynamic model and the curve are one model)."""
    r = RIDER_PRESETS["trained-amateur"].cp
    dt = 0.25
    n = int(4 * 3600 / dt)
    sof, p = 0.0, np.empty(n)
    for i in range(n):
        p[i] = float(cpm.available_power_w(sof, (i + 0.5) * dt, r))
        sof = float(cpm.sof_step(sof, p[i], (i + 0.5) * dt, dt, r))
    durations = np.array([10, 60, 300, 1200, 3600, 7200, 14400])
    mean = np.cumsum(p)[(durations / dt).astype(int) - 1] * dt / durations
    np.testing.assert_allclose(mean, cpm.power_duration_w(durations, r), rtol=0.01)


def test_running_mean_of_cp_is_the_decline_of_the_curve() -> None:
    r = RIDER_PRESETS["recreational"].cp
    for T in (600.0, 1800.0, 5400.0, 20000.0):
        integral, _ = quad(lambda t: float(cpm.cp_at_time_w(t, r)), 0.0, T, limit=200)
        assert integral / T == pytest.approx(float(cpm.mean_cp_w(T, r)), rel=1e-7)


def test_decline_follows_the_omni_domain_model() -> None:
    """Puchowicz et al. 2020: P(T) = W'/T (1 - exp(-T (Pmax - CP)/W')) + CP - A ln(T/TCPmax)
    past 30 min. The rounded curve stays within 0.18 A of it at the kink and within 1 % of A
    a factor of three away from it."""
    for spec in ("recreational", "trained-amateur", "elite"):
        # OmPD's term alone: without the late drop of durable long-ride power
        # (model/fatigue_decline.py, tests/riders/test_fatigue_decline.py)
        r = dataclasses.replace(RIDER_PRESETS[spec].cp, late_decline_w=0.0)
        t = np.geomspace(5.0, 8 * 3600.0, 400)
        diff = np.abs(cpm.power_duration_w(t, r) - cpm.ompd_power_w(t, r))
        assert diff.max() <= 0.18 * r.decline_w
        far = (t <= r.decline_onset_s / 3) | (t >= 3 * r.decline_onset_s)
        assert diff[far].max() <= 0.01 * r.decline_w
        # The published log term, at 4 h: A ln(8).
        assert float(cpm.pd_decline_w(14400.0, r)) == pytest.approx(r.decline_w * np.log(8),
                                                                    rel=0.001)


@pytest.mark.parametrize("name", ["recreational", "trained-amateur", "elite"])
def test_four_hour_power_well_below_one_hour_power(name: str) -> None:
    r = RIDER_PRESETS[name].cp
    ratio = float(cpm.power_duration_w(14400.0, r) / cpm.power_duration_w(3600.0, r))
    assert 0.80 <= ratio <= 0.94
    if name == "trained-amateur":
        assert ratio <= 0.92


def test_casadi_and_numpy_agree() -> None:
    r = RIDER_PRESETS["trained-amateur"].cp
    s, p, t, e = ca.SX.sym("s"), ca.SX.sym("p"), ca.SX.sym("t"), ca.SX.sym("e")
    # the NLP's form: the excess power lifted into a variable e, at its optimum max(P - CP, 0)
    f = ca.Function("f", [s, p, t, e], [cpm.dsof_dt_per_s(s, p, t, r, excess_w=e),
                                        cpm.available_power_w(s, t, r)])
    for args in [(0.2, 400.0, 100.0), (0.7, 100.0, 9000.0), (1.0, 230.0, 20000.0)]:
        excess = max(args[1] - float(cpm.cp_at_time_w(args[2], r)), 0.0)
        sym = [float(v) for v in f(*args, excess)]
        num = [float(cpm.dsof_dt_per_s(*args, r)), float(cpm.available_power_w(args[0],
                                                                                args[2], r))]
        assert sym == pytest.approx(num, rel=1e-12)
    # numpy has the exact kink: nothing spent at CP, from a fresh start
    assert float(cpm.dsof_dt_per_s(0.0, r.cp_w, 0.0, r)) == 0.0
    # Without the lift a symbolic caller gets the smooth max, differentiable at P = CP: the
    # derivative in P is continuous there.
    jac = ca.Function("j", [s, p, t], [ca.jacobian(cpm.dsof_dt_per_s(s, p, t, r), p)])
    below = float(jac(0.5, r.cp_w - 0.01, 0.0))
    above = float(jac(0.5, r.cp_w + 0.01, 0.0))
    assert abs(above - below) < 0.01 / r.w_prime_j


def test_sof_step_never_leaves_zero_to_one_at_available_power() -> None:
    r = RIDER_PRESETS["elite"].cp
    sof = np.linspace(0.0, 1.0, 11)
    for t in (0.0, 3600.0, 20000.0):
        p = cpm.available_power_w(sof, t, r)
        nxt = cpm.sof_step(sof, p, t, 1.0, r)
        assert np.all(nxt >= 0.0) and np.all(nxt <= 1.0 + 1e-12)
        rest = cpm.sof_step(sof, 0.0, t, 60.0, r)
        assert np.all(rest <= sof) and np.all(rest >= 0.0)


def test_no_window_of_a_ride_holds_more_work_than_the_window_bound() -> None:
    """``window_work_bound_j``, the check's bound on a long climb, holds for every window of a
    ride the model allows, wherever in the ride it starts (here: all out, a rest, all out
    again, from a rider with a long-ride decline), and lies between the fresh curve's work
    and P_max T."""
    from ebike_ocp.model import rider_model
    from ebike_ocp.params import Params

    rider = rider_model(RIDER_PRESETS["recreational"].apply(Params()))
    r = rider.rider
    dt = 1.0  # each step at the most the limit allows at both its ends (the DP's rule)
    t = np.arange(0.0, 2 * 3600.0, dt)
    sof, p = 0.0, np.empty(t.size)
    for i, ti in enumerate(t):
        resting = 1800.0 <= ti < 2400.0
        p[i] = 0.5 * r.cp_w if resting else float(rider.step_power_limit_w(sof, dt, ti))
        sof = float(cpm.sof_step(sof, p[i], ti, dt, r))
    work = np.concatenate([[0.0], np.cumsum(p) * dt])
    durations = np.array([10, 60, 300, 1200, 3600])
    bound = cpm.window_work_bound_j(durations.astype(float), r)
    for n, b in zip(durations, bound, strict=True):
        assert np.max(work[n:] - work[:-n]) <= b * (1.0 + 1e-9)
    assert np.all(bound >= durations * cpm.power_duration_w(durations.astype(float), r))
    assert np.all(bound <= durations * r.p_max_w) and np.all(np.diff(bound) > 0.0)
