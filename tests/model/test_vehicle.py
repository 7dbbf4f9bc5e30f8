"""Bicycle and battery equations against the power balance and Eq. 6."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from ebike_ocp.model import (
    aero_force_n,
    battery_current_a,
    battery_power_w,
    cadence_radps,
    dsoc_dt_per_s,
    gear_ratios,
    road_force_n,
    smooth_cadence_radps,
    time_rates,
)
from ebike_ocp.params import RPM_TO_RADPS, Environment, Params

P = Params()


def test_steady_speed_on_flat_road_matches_the_power_balance() -> None:
    # Hand: eta_g P = (0.5 rho Cd A v^2 + m g mu) v at steady state.
    power = 250.0
    m_g_mu = 100.6 * 9.81 * 0.0032
    k = 0.5 * 1.2 * 0.9 * 0.4
    v_ss = brentq(lambda v: (k * v * v + m_g_mu) * v - 0.95 * power, 0.1, 30.0)
    cad = 9.0  # rad/s; the cadence drives the fatigue only
    rates = time_rates(v_ss, 0.0, 1.0, power, 0.0, 0.0, cad, 0.0, 0.0, P)
    assert rates.dv_dt == pytest.approx(0.0, abs=1e-5)
    # A little slower accelerates, a little faster decelerates.
    assert time_rates(v_ss - 0.5, 0, 1, power, 0, 0, cad, 0.0, 0.0, P).dv_dt > 0
    assert time_rates(v_ss + 0.5, 0, 1, power, 0, 0, cad, 0.0, 0.0, P).dv_dt < 0


def test_road_force_uses_the_slope_angle() -> None:
    grade = 0.1
    theta = np.arctan(grade)
    by_hand = 100.6 * 9.81 * (0.0032 * np.cos(theta) + np.sin(theta))
    assert road_force_n(grade, P) == pytest.approx(by_hand, rel=1e-12)


def test_headwind_adds_to_air_speed() -> None:
    windy = Params(environment=Environment(wind_speed_mps=3.0))
    # Equal to the sharp formula up to the 0.05 m/s rounding of |v_air|.
    by_hand = 0.5 * 1.2 * 0.9 * 0.4 * 13.0**2
    assert aero_force_n(10.0, 3.0, windy) == pytest.approx(by_hand, rel=1e-4)
    assert aero_force_n(2.0, -5.0, P) < 0.0  # a strong tailwind pushes


def test_soc_falls_at_the_rate_of_eq_6() -> None:
    p_batt = 500.0
    v_oc, r, c = 26.0, 0.1, 9.6 * 3600.0
    current = (v_oc - np.sqrt(v_oc**2 - 4 * r * p_batt)) / (2 * r)
    assert battery_current_a(p_batt, P) == pytest.approx(current)
    assert dsoc_dt_per_s(p_batt, P) == pytest.approx(-current / c)
    # Terminal power = V I - R I^2 (the internal loss is paid by the battery).
    assert v_oc * current - r * current**2 == pytest.approx(p_batt)
    assert dsoc_dt_per_s(-300.0, P) > 0.0


def test_motor_efficiency_applies_both_ways() -> None:
    eta = P.motor.efficiency
    assert battery_power_w(600.0, P) == pytest.approx(600.0 / eta, rel=1e-6)
    assert battery_power_w(-600.0, P) == pytest.approx(-600.0 * eta, rel=1e-6)
    assert battery_power_w(0.0, P) == 0.0
    # Smooth and monotone through zero.
    p = np.linspace(-100, 100, 401)
    assert np.all(np.diff(battery_power_w(p, P)) > 0)


def test_gears_keep_cadence_near_preferred_above_lowest_gear_speed() -> None:
    g_min = gear_ratios(P)[0]
    v_low = P.drivetrain.preferred_cadence_radps * g_min * P.bike.wheel_radius_m
    v = np.linspace(v_low * 1.05, 14.0, 200)
    rpm = cadence_radps(v, P) / RPM_TO_RADPS
    assert np.all(np.abs(rpm - 90.0) < 9.0)  # within half a gear step
    # Below: the lowest gear, cadence proportional to speed.
    assert cadence_radps(2.0, P) == pytest.approx(2.0 / (g_min * P.bike.wheel_radius_m))
    # The smooth model follows the same rule.
    assert smooth_cadence_radps(2.0, P) == pytest.approx(cadence_radps(2.0, P), rel=0.02)
    assert smooth_cadence_radps(10.0, P) == pytest.approx(90 * RPM_TO_RADPS, rel=0.01)


def test_one_model_evaluates_symbolically_and_numerically_alike() -> None:
    v, sof, pr, pem, grade = 7.0, 0.4, 300.0, 200.0, 0.05
    cad = smooth_cadence_radps(v, P)
    num = time_rates(v, sof, 0.5, pr, pem, 0.0, cad, grade, 1.0, P)
    xs = ca.SX.sym("x", 5)
    cad_s = smooth_cadence_radps(xs[0], P)
    sym = time_rates(xs[0], xs[1], 0.5, xs[2], xs[3], 0.0, cad_s, xs[4], 1.0, P)
    f = ca.Function("f", [xs], [ca.vertcat(*sym)])
    out = np.array(f([v, sof, pr, pem, grade])).ravel()
    assert out == pytest.approx(np.array(num), rel=1e-12)


def test_gear_selection_keeps_the_shape_of_its_input() -> None:
    v = np.linspace(1.0, 14.0, 12).reshape(3, 4)
    g = cadence_radps(v, P)
    assert g.shape == (3, 4)
    assert g[1, 2] == pytest.approx(cadence_radps(float(v[1, 2]), P))


def test_drive_power_inverses_agree_with_eq_1() -> None:
    """The strategies' and the guess's inversions of Eq. 1 are the model's own: the crank power
    for a wheel power gives that wheel power back, and the drive force for an acceleration
    gives that acceleration back through ``acceleration_mps2``."""
    from ebike_ocp.model import (
        acceleration_mps2,
        drive_power_w,
        required_drive_force_n,
        rider_power_for_wheel_w,
    )

    p_wheel = np.array([-50.0, 0.0, 180.0, 400.0])
    assert np.allclose(drive_power_w(rider_power_for_wheel_w(p_wheel, P), 0.0, P), p_wheel)
    assert drive_power_w(200.0, 100.0, P) == pytest.approx(
        P.bike.drivetrain_efficiency * 200.0 + 100.0)
    v, a, grade, wind = 7.0, 0.3, 0.04, 2.0
    force = required_drive_force_n(v, a, grade, wind, P)
    assert acceleration_mps2(v, force, 0.0, grade, wind, P) == pytest.approx(a)
