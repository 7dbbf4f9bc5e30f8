"""Fatigue model (Eqs. 2-5) against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ebike_ocp.model import (
    crank_power_w,
    dsof_dt_per_s,
    dynamic_force_limit_n,
    equilibrium_sof,
    f_max_iso_n,
    sof_from_f_max_iso,
    sustainable_pedal_force_n,
    threshold_force_n,
)
from ebike_ocp.params import RPM_TO_RADPS, Params

P = Params()


def test_threshold_force_is_the_papers_468_n() -> None:
    # F_th = MVC R/(2k) (-1 + sqrt(1 + 4k/R)) with k = 0.0153, R = 0.0063, MVC = 1000 N.
    k, r = 0.0153, 0.0063
    by_hand = 1000.0 * r / (2 * k) * (-1 + math.sqrt(1 + 4 * k / r))
    assert threshold_force_n(P.rider) == pytest.approx(by_hand, rel=1e-12)
    assert threshold_force_n(P.rider) == pytest.approx(468.0, abs=0.5)


def test_sof_is_zero_fresh_and_one_at_threshold() -> None:
    assert sof_from_f_max_iso(P.rider.mvc_n, P.rider) == 0.0
    assert sof_from_f_max_iso(threshold_force_n(P.rider), P.rider) == pytest.approx(1.0)
    assert f_max_iso_n(0.3, P.rider) == pytest.approx(
        1000.0 - 0.3 * (1000.0 - threshold_force_n(P.rider))
    )


def test_threshold_force_held_at_full_fatigue_is_an_equilibrium() -> None:
    # At SOF = 1 the available isometric force is F_th; applying exactly it balances Eq. 2.
    assert dsof_dt_per_s(1.0, threshold_force_n(P.rider), P.rider) == pytest.approx(0.0, abs=1e-12)


def test_rested_rider_recovers_and_loaded_rider_fatigues() -> None:
    assert dsof_dt_per_s(0.5, 0.0, P.rider) < 0.0
    assert dsof_dt_per_s(0.0, 300.0, P.rider) > 0.0


@pytest.mark.parametrize("force_n", [100.0, 250.0, 400.0])
def test_sof_under_constant_force_converges_to_analytic_equilibrium(force_n: float) -> None:
    sol = solve_ivp(
        lambda _t, y: [dsof_dt_per_s(y[0], force_n, P.rider)], (0.0, 3000.0), [0.0], rtol=1e-10
    )
    # Hand: -k F_mi F / MVC + R (MVC - F_mi) = 0  ->  F_mi = R MVC / (k F / MVC + R).
    f_mi = 0.0063 * 1000.0 / (0.0153 * force_n / 1000.0 + 0.0063)
    by_hand = (1000.0 - f_mi) / (1000.0 - threshold_force_n(P.rider))
    assert sol.y[0, -1] == pytest.approx(by_hand, abs=1e-6)
    assert equilibrium_sof(force_n, P.rider) == pytest.approx(by_hand, rel=1e-12)


def test_dynamic_force_limit_scales_with_cadence() -> None:
    omega = 10.0
    assert dynamic_force_limit_n(0.0, omega, P.rider) == pytest.approx(1000.0 * (1 - 10 / 20))
    assert dynamic_force_limit_n(0.0, 20.0, P.rider) == pytest.approx(0.0)


def test_sustainable_power_at_90_rpm_matches_hand_calculation() -> None:
    # c = 1 - 9.4248/20; (k c/MVC) F^2 + R F - R MVC = 0 -> F_mi ~ 575 N; F = c F_mi ~ 304 N.
    omega = 90 * RPM_TO_RADPS
    f = sustainable_pedal_force_n(omega, P)
    c = 1 - omega / 20.0
    a = 0.0153 * c / 1000.0
    f_mi = (-0.0063 + math.sqrt(0.0063**2 + 4 * a * 0.0063 * 1000.0)) / (2 * a)
    assert f == pytest.approx(c * f_mi, rel=1e-12)
    assert crank_power_w(f, omega, P) == pytest.approx(494.0, abs=1.0)
    # Held at that force, the fatigue settles where the force equals the limit.
    sof_eq = equilibrium_sof(f, P.rider)
    assert sof_eq == pytest.approx(0.80, abs=0.01)
    assert dynamic_force_limit_n(sof_eq, omega, P.rider) == pytest.approx(f, rel=1e-9)


def test_500_w_at_70_rpm_lasts_about_two_minutes() -> None:
    # MODEL.md: at 70 rpm a 500 W effort needs ~395 N, and the limit is reached in ~2 min.
    omega = 70 * RPM_TO_RADPS
    force = 500.0 / (P.bike.crank_length_m * omega)
    assert force == pytest.approx(395.0, abs=1.0)

    def limit_reached(_t: float, y: np.ndarray) -> float:
        return dynamic_force_limit_n(y[0], omega, P.rider) - force

    # (the ignore below: solve_ivp reads an event's terminal attribute, set on the function)
    limit_reached.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        lambda _t, y: [dsof_dt_per_s(y[0], force, P.rider)], (0, 1000), [0.0],
        events=limit_reached, rtol=1e-9,
    )
    assert 90.0 < sol.t_events[0][0] < 150.0
