"""Resistive forces on the bicycle (Eq. 1): aerodynamic drag and the road force."""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model.backend import cos, smooth_abs, sqrt
from ebike_ocp.params import Params


def aero_force_n(v_mps: Any, headwind_mps: Any, p: Params) -> Any:
    """Drag, N: 0.5 rho C_d A v_air |v_air| with v_air = v + headwind (tailwind < 0).

    The |v_air| is rounded within ``environment.air_speed_smoothing_mps`` of zero so that a
    tailwind equal to the riding speed does not break the NLP's derivatives.
    """
    env, bike = p.environment, p.bike
    v_air = v_mps + headwind_mps
    k = 0.5 * env.air_density_kgpm3 * bike.drag_coefficient * bike.frontal_area_m2
    return k * v_air * smooth_abs(v_air, env.air_speed_smoothing_mps)


def headwind_from_drag_mps(v_mps: float, drag_n: float, p: Params, lo_mps: float,
                           hi_mps: float) -> float:
    """The headwind, m/s, at which the drag at speed ``v_mps`` is ``drag_n`` (the drag force
    inverted numerically; clamped to [lo_mps, hi_mps])."""

    def residual(hw: float) -> float:
        return float(aero_force_n(v_mps, hw, p)) - drag_n

    if residual(lo_mps) >= 0.0:
        return lo_mps
    if residual(hi_mps) <= 0.0:
        return hi_mps
    from scipy.optimize import brentq  # here: importing the model needs no SciPy

    return float(brentq(residual, lo_mps, hi_mps, xtol=1e-4))


def road_force_n(grade: Any, p: Params) -> Any:
    """Gravity plus rolling resistance, N: m g (mu cos(theta) + sin(theta)), tan(theta) = grade.

    ``grade`` is rise over horizontal run (0.1 = 10 %).
    """
    m_g = p.total_mass_kg * p.environment.gravity_mps2
    inv_hyp = 1.0 / sqrt(1.0 + grade * grade)  # cos(theta)
    return m_g * (p.bike.rolling_resistance + grade) * inv_hyp


STEADY_SPEED_TOL_MPS = 1e-9  # steady_speed_mps: Newton's last step, m/s


def steady_speed_mps(
    p_wheel_w: np.ndarray, grade: np.ndarray, headwind: np.ndarray, p: Params
) -> np.ndarray:
    """Speed at which wheel power ``p_wheel_w`` (W) balances drag and road force on
    ``grade`` (rise over run) against ``headwind`` (m/s), m/s (vectorised Newton, numpy).

    Starts above any physical root and descends onto the largest one of
    F_aero(v) v + F_road v - P = 0 (at least 0.05 m/s).
    """
    f_road = road_force_n(grade, p)
    v = np.full(np.shape(grade), 30.0)
    dv_eps = 1e-4
    for _ in range(40):
        f_res = (aero_force_n(v, headwind, p) + f_road) * v - p_wheel_w
        df = (aero_force_n(v + dv_eps, headwind, p) + f_road) * (v + dv_eps) - p_wheel_w - f_res
        v_next = np.maximum(v - f_res / np.maximum(df / dv_eps, 1e-3), 0.05)
        # converged everywhere (quadratically, from above): the remaining sweeps change nothing
        # a caller needs (the initial guess runs this ~60 times, its assist bisection)
        done = np.max(np.abs(v_next - v), initial=0.0) < STEADY_SPEED_TOL_MPS
        v = v_next
        if done:
            break
    return v


def resistance_force_n(v_mps: Any, grade: Any, headwind_mps: Any, p: Params) -> Any:
    """Total resistance, N: drag plus road force."""
    return aero_force_n(v_mps, headwind_mps, p) + road_force_n(grade, p)


def headwind_mps(heading_rad: Any, p: Params) -> Any:
    """Head-wind component along the direction of travel, m/s (negative for a tailwind).

    The wind blows from ``environment.wind_from_deg`` (clockwise from north); riding towards
    that direction meets it head on.
    """
    wind = p.environment
    return wind.wind_speed_mps * cos(np.deg2rad(wind.wind_from_deg) - heading_rad)
