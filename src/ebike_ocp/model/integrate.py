"""One integrator step of the model in distance, for every method that re-integrates a ride
under held controls (the checks' fine re-integration, the DP's forward pass)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model.drivetrain import CadenceFn
from ebike_ocp.model.dynamics import dt_dx_s_per_m, per_metre, time_rates
from ebike_ocp.model.motor import motor_model
from ebike_ocp.model.rider import RiderModel
from ebike_ocp.params import Params

V_FLOOR_MPS = 1e-3  # the spatial form needs v > 0; a plan never gets near this


def distance_rates(
    y: np.ndarray, p_rider_w: Any, p_em_w: Any, brake_n: Any, grade: Any, headwind_mps: Any,
    cadence: CadenceFn, p: Params, rider: RiderModel, fade_assist: bool = False,
) -> np.ndarray:
    """d/dx of y = (t, v, SOF, SOC) under held controls (numpy; y may be (4,) or (4, batch)).
    ``fade_assist``: ``p_em_w`` is the motor's command, its assist faded by the drive's
    cut-off at each speed (``MotorModel.faded_command_w``; the DP's forward pass)."""
    v = np.maximum(y[1], V_FLOOR_MPS)
    if fade_assist:
        p_em_w = motor_model(p).faded_command_w(p_em_w, v)
    # y[0] is the time since the start: a rider with a long-ride decline reads it
    r = time_rates(v, y[2], y[3], p_rider_w, p_em_w, brake_n, cadence(v, p), grade,
                   headwind_mps, p, rider=rider, elapsed_s=y[0])
    return np.stack([dt_dx_s_per_m(v) * np.ones_like(v), *per_metre(r, v)])


def rk4_distance_step(
    y: np.ndarray, h_m: float, p_rider_w: Any, p_em_w: Any, brake_n: Any, grade: Any,
    headwind_mps: Any, cadence: CadenceFn, p: Params, rider: RiderModel,
    fade_assist: bool = False,
) -> np.ndarray:
    """One classical RK4 step of ``h_m`` metres of (t, v, SOF, SOC), controls and road held
    (``fade_assist``: see :func:`distance_rates`)."""

    def f(yy: np.ndarray) -> np.ndarray:
        return distance_rates(yy, p_rider_w, p_em_w, brake_n, grade, headwind_mps, cadence, p,
                              rider, fade_assist)

    k1 = f(y)
    k2 = f(y + 0.5 * h_m * k1)
    k3 = f(y + 0.5 * h_m * k2)
    k4 = f(y + h_m * k3)
    return y + h_m / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
