"""The limits of an e-bike's motor (``params.Motor``, the classes of ``params.ebike``).

Written once for numpy and CasADi alike. With the motor's power at the wheel P_EM
(> 0 assist, < 0 regeneration), the rider's crank power P_rider and the speed v:

* speed cut-off: P_EM <= P_mot_max c(v), where the assist factor c falls from 1 at
  v_cut - w to 0 at the cut-off speed v_cut (``motor.assist_cutoff_kmh``) along the quintic
  smoothstep s^3 (10 - 15 s + 6 s^2), s = (v_cut - v) / w (``motor.assist_taper_kmh``). That
  is the regulation's "progressively reduced and finally cut off", twice continuously
  differentiable (IPOPT needs no other smoothing) and exactly zero at and above v_cut;
* assist ratio: P_EM <= r eta_g P_rider, the ratio r being the mode's
  (``motor.assist_mode``) or, on a pedelec (``motor.pedal_required``), the largest the drive
  gives (``motor.assist_ratio_max``). Pedal-required follows from it: no rider power, no
  assistance. A throttle bike without a mode has no ratio limit (a free split);
* regeneration: P_EM >= -P_gen_max, where P_gen_max = 0 is a drive that cannot regenerate.

The NLP carries the cut-off in its dynamics (the motoring command times c(v):
``MotorModel.command_fade``) and the ratio as a constraint (:func:`ratio_margin_w`); the DP,
the simulator and the checks clip or test with :func:`motor_limit_w` (through
``MotorModel.motoring_limit_w``).
"""

from __future__ import annotations

import math
from typing import Any, cast

import casadi as ca
import numpy as np

from ebike_ocp.model.backend import is_symbolic
from ebike_ocp.params import Motor, Params

KMH_PER_MPS = 3.6
OFF_MODE = "off"  # the plan's name for a section ridden without assistance (ratio 0)


def has_speed_cutoff(m: Motor) -> bool:
    """True if the motor's assistance ends at a speed."""
    return math.isfinite(m.assist_cutoff_kmh)


def cutoff_speed_mps(m: Motor) -> float:
    """The assist cut-off speed, m/s (inf: none)."""
    return m.assist_cutoff_kmh / KMH_PER_MPS


def motor_section(p: Params) -> Motor:
    """``p.motor`` as the e-bike rules read it: a :class:`~ebike_ocp.params.Motor`, the one
    motor section with a cut-off, an assist ratio and modes (for the type checker: the value
    is ``p.motor`` itself)."""
    return cast(Motor, p.motor)


def full_assist_speed_mps(p: Params) -> float | None:
    """The highest speed with the motor's full assist, m/s: the cut-off less the taper over
    which :func:`assist_speed_factor` fades it; None without a cut-off."""
    m = motor_section(p)
    if not has_speed_cutoff(m):
        return None
    return cutoff_speed_mps(m) - m.assist_taper_kmh / KMH_PER_MPS


def _clip01(x: Any) -> Any:
    if is_symbolic(x):
        return ca.fmin(ca.fmax(x, 0.0), 1.0)
    return np.clip(x, 0.0, 1.0)


def assist_speed_factor(v_mps: Any, m: Motor) -> Any:
    """c(v), -: the fraction of the peak power the motor may assist with at speed ``v_mps``
    (1 well below the cut-off, 0 at and above it; 1 everywhere without a cut-off)."""
    if not has_speed_cutoff(m):
        return 1.0 + 0.0 * v_mps
    s = _clip01((cutoff_speed_mps(m) - v_mps) / (m.assist_taper_kmh / KMH_PER_MPS))
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def assist_power_limit_w(v_mps: Any, p: Params) -> Any:
    """The largest assist power at the wheel at speed ``v_mps``, W: P_mot_max c(v)."""
    return p.motor.p_motoring_max_w * assist_speed_factor(v_mps, motor_section(p))


def mean_assist_factor(v0_mps: Any, v1_mps: Any, m: Motor) -> Any:
    """The mean of c(v) over a segment whose speed runs linearly from ``v0_mps`` to
    ``v1_mps`` (Simpson's rule), -: what a constant command delivers on average there."""
    vm = 0.5 * (v0_mps + v1_mps)
    return (assist_speed_factor(v0_mps, m) + 4.0 * assist_speed_factor(vm, m)
            + assist_speed_factor(v1_mps, m)) / 6.0


def mode_ratio(m: Motor, mode: str) -> float:
    """The assist ratio of the mode called ``mode`` (``"off"``: 0)."""
    if mode == OFF_MODE:
        return 0.0
    try:
        return float(m.assist_mode_ratios[m.assist_mode_names.index(mode)])
    except ValueError:
        raise ValueError(f"{mode!r} is not an assist mode of this motor") from None


def ratio_bound(m: Motor) -> float:
    """The assist ratio that bounds the motor everywhere (before any per-section choice): the
    set mode's; on a pedelec without a fixed mode (or with ``auto``) the largest the drive
    gives; inf (no ratio limit) on a throttle bike without a mode."""
    if m.assist_mode not in ("", "auto"):
        return mode_ratio(m, m.assist_mode)
    return m.assist_ratio_max if m.pedal_required else math.inf


def limits_ratio(m: Motor) -> bool:
    """True if the motor's power is bounded by a ratio of the rider's."""
    return math.isfinite(ratio_bound(m)) or m.assist_mode == "auto"


def ratio_power_limit_w(p_rider_w: Any, ratio: Any, p: Params) -> Any:
    """The assist allowed by the ratio ``ratio``, W at the wheel: r eta_g P_rider."""
    return ratio * p.bike.drivetrain_efficiency * p_rider_w


def ratio_margin_w(p_motoring_w: Any, p_rider_w: Any, ratio: Any, p: Params) -> list[Any]:
    """The assist-ratio constraint as a margin, W (>= 0 where it holds): r eta_g P_rider -
    P_mot, or no margin (an empty list) when the motor is not ratio-limited."""
    if not limits_ratio(motor_section(p)):
        return []
    return [ratio_power_limit_w(p_rider_w, ratio, p) - p_motoring_w]


def motor_limit_w(v_mps: Any, p_rider_w: Any, p: Params, ratio: Any = None) -> np.ndarray:
    """The largest assist power at the wheel, W (numpy): the peak, the speed cut-off at
    ``v_mps`` and the assist ratio (``ratio``; None: :func:`ratio_bound`) together."""
    r = ratio_bound(motor_section(p)) if ratio is None else ratio
    lim = np.asarray(assist_power_limit_w(np.asarray(v_mps, dtype=float), p), dtype=float)
    if np.all(np.isinf(r)):
        return lim
    with np.errstate(invalid="ignore"):  # inf * 0 where the rider does not pedal
        by_ratio = ratio_power_limit_w(np.asarray(p_rider_w, dtype=float), r, p)
    by_ratio = np.where(np.isnan(by_ratio), 0.0, by_ratio)
    return np.minimum(lim, np.maximum(by_ratio, 0.0))


def smallest_mode(required_ratio: Any, m: Motor, *, tol: float = 1e-6) -> list[str]:
    """For each required assist ratio, the weakest mode that gives it (``"off"`` where none
    is needed, the strongest where none suffices)."""
    names = [OFF_MODE, *m.assist_mode_names]
    ratios = np.array([0.0, *m.assist_mode_ratios])
    order = np.argsort(ratios, kind="stable")
    out = []
    for r in np.atleast_1d(np.asarray(required_ratio, dtype=float)):
        ok = [i for i in order if ratios[i] >= r - tol]
        out.append(names[ok[0] if ok else order[-1]])
    return out
