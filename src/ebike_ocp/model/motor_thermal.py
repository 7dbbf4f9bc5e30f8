"""The motor's temperature and the derate it causes (issue 23, item 4).

One thermal node (the windings) over ambient air, heated by losses that grow with the square of
the power and cooled in proportion to the rise (Newton's law):

    dT/dt = (T_amb + dT_r (P+ / P_rated)^2 - T) / tau,      P+ = max(P_em, 0)

so that at the continuous rating the windings settle at T_amb + dT_r = the derate onset
(``params.motor_thermal``: what a continuous rating means), and sustained assist above it heats
them past it within about tau. The drive then derates the motor's largest power linearly to zero
between the derate onset and the cut-off:

    P_em <= P_peak x derate(T),   derate(T) = clip((T_cut - T) / (T_cut - T_derate), 0, 1)

The state is carried by the NLP (a fourth state T_m, ``ocp.transcription``, for a motor whose
heat can bind: :func:`heat_can_bind`) and the simulator (:func:`temp_step_c` per step, the
derate on the motor's available power); the DP does not carry it and says so
(``motor_heat.NOT_MODELLED``). ``temperature_series_c`` evaluates it on any plan's motor power
(plan.csv's ``motor_temp_c``). Functions take numbers, numpy arrays or CasADi symbols (through
:mod:`model.backend`) except the series and the step (numpy).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model.backend import fmax, smooth_pos
from ebike_ocp.params.components import Motor, MotorParameters
from ebike_ocp.params.motor_thermal import MotorThermal


def heat_can_bind(m: MotorParameters) -> bool:
    """True if the motor's heat can ever derate it: its peak is above its continuous rating.
    (From ambient, power at most the rating keeps the windings below the derate onset, which
    the rating settles at: the thermal state then changes nothing and no method carries it.)
    A motor section without a rating (not a :class:`Motor`) never derates."""
    return bool(m.p_motoring_max_w > rated_power_w(m) and m.p_motoring_max_w > 0.0)


def rated_power_w(m: MotorParameters) -> float:
    """The continuous rating of motor section ``m``, W (its peak where it has no rating)."""
    return float(m.p_rated_w) if isinstance(m, Motor) else float(m.p_motoring_max_w)


def thermal_of(m: MotorParameters) -> MotorThermal:
    """The thermal model of motor section ``m`` (the defaults for a section without one)."""
    return MotorThermal.of(m) if isinstance(m, Motor) else MotorThermal()


def steady_temperature_c(p_em_w: Any, p_rated_w: float, th: MotorThermal) -> Any:
    """The winding temperature held power ``p_em_w`` settles at, degC."""
    x = fmax(p_em_w, 0.0) / p_rated_w
    return th.ambient_c + th.rating_rise_k * x * x


def dtemp_dt_k_per_s(temp_c: Any, p_em_w: Any, p_rated_w: float, th: MotorThermal,
                     smoothing_w: float | None = None) -> Any:
    """dT/dt, K/s; ``smoothing_w``: a smooth max(P, 0) of that width (an NLP needs
    derivatives; it can only add heat)."""
    p = fmax(p_em_w, 0.0) if smoothing_w is None else smooth_pos(p_em_w, smoothing_w)
    x = p / p_rated_w
    return (th.ambient_c + th.rating_rise_k * x * x - temp_c) / th.time_constant_s


def derate_factor(temp_c: Any, th: MotorThermal) -> Any:
    """The fraction of the motor's peak power the drive allows at ``temp_c`` (1 below the
    derate onset, 0 at the cut-off; numpy)."""
    if type(temp_c) in (float, np.float64):  # the simulator's steps (np.clip on a float: ~3 us)
        x = (th.cutoff_c - temp_c) / (th.cutoff_c - th.derate_start_c)
        return min(max(float(x), 0.0), 1.0)
    t = np.asarray(temp_c, dtype=float)
    out = np.clip((th.cutoff_c - t) / (th.cutoff_c - th.derate_start_c), 0.0, 1.0)
    return out if out.ndim else float(out)


def derate_margin_w(temp_c: Any, p_em_w: Any, p_peak_w: float, th: MotorThermal) -> Any:
    """>= 0 where the drive allows ``p_em_w`` at ``temp_c``: P_peak (T_cut - T) / (T_cut -
    T_derate) - P_em, W. With the box bound P_em <= P_peak it is the linear derate exactly
    (the looser of the two below the onset); CasADi-ready (no clip)."""
    span = th.cutoff_c - th.derate_start_c
    return p_peak_w * (th.cutoff_c - temp_c) / span - p_em_w


def temp_step_c(temp_c: float, p_em_w: float, dt_s: float, p_rated_w: float,
                th: MotorThermal) -> float:
    """The winding temperature after ``dt_s`` s at motor power ``p_em_w`` held, degC (the
    exact exponential step of the linear ODE)."""
    target = float(steady_temperature_c(float(p_em_w), p_rated_w, th))
    return target + (float(temp_c) - target) * float(np.exp(-dt_s / th.time_constant_s))


def temperature_series_c(time_s: np.ndarray, p_em_w: np.ndarray, p_rated_w: float,
                         th: MotorThermal, *, temp0_c: float | None = None) -> np.ndarray:
    """The winding temperature at each row of a piecewise-constant motor-power record, degC
    (``p_em_w[i]`` held from ``time_s[i]`` to ``time_s[i + 1]``; the exact exponential step of
    each segment); starts at ambient unless ``temp0_c``."""
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(p_em_w, dtype=float)
    target = np.asarray(steady_temperature_c(p, p_rated_w, th), dtype=float)
    out = np.empty_like(t)
    out[0] = th.ambient_c if temp0_c is None else temp0_c
    decay = np.exp(-np.diff(t) / th.time_constant_s)
    for i in range(1, t.size):
        out[i] = target[i - 1] + (out[i - 1] - target[i - 1]) * decay[i - 1]
    return out
