"""A cheap, vectorised ride that seeds IPOPT: quasi-steady speeds under a terrain-aware split.

The rider holds 90 % of the power they can sustain at the preferred cadence. The motor assists
in proportion to how much steeper the road is than a threshold grade g0 (full power 10 % above
it), regenerates what is not needed to hold the speed limit (the rider keeps pedalling there),
and g0 is found by bisection so that the battery just reaches a small reserve. On each interval
the bicycle rides the steady speed of its wheel power, clamped to the speed limits; SOF and SOC
are then integrated forward along the resulting times with the shared model. The guess need not
be feasible; a terrain-aware split starts IPOPT closer to the optimum than a constant assist
(40 instead of 122 iterations on the Tunitas/Page Mill ride at dx = 125 m).
"""

from __future__ import annotations

import numpy as np

from ebike_ocp.model import (
    battery_power_w,
    drive_power_w,
    dsoc_dt_per_s,
    motor_model,
    resistance_force_n,
    rider_model,
    smooth_cadence_radps,
    steady_speed_mps,
)
from ebike_ocp.params import Params

GUESS_RIDER_FRACTION = 0.9  # of the sustainable power: a margin for the fatigue limit
GUESS_ASSIST_SPAN = 0.10  # grade above the threshold at which the assist reaches full power
GUESS_SOC_RESERVE = 0.05  # the bisection empties the battery down to this
GUESS_MIN_SPEED_MPS = 1.5
BISECTION_STEPS = 30


def initial_guess(
    nodes_m: np.ndarray,
    grade: np.ndarray,
    headwind: np.ndarray,
    p: Params,
    x_initial: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """States at the nodes (3 x N+1) and controls (3 x N), physical units."""
    v, p_r, p_em, brake, dt, soc = _guess_ride(nodes_m, grade, headwind, p, x_initial)
    rider = rider_model(p)
    cadence = smooth_cadence_radps(v, p)
    sof = np.empty(len(nodes_m))
    sof[0] = x_initial[1]
    for i in range(len(dt)):  # an explicit step per interval is plenty for a guess
        rate = rider.dsof_dt_per_s(sof[i], p_r[i], cadence[i])
        sof[i + 1] = np.clip(sof[i] + dt[i] * rate, 0, 1)
    states = np.vstack([np.concatenate([[x_initial[0]], v]), sof, np.clip(soc, 0.0, 1.0)])
    return states, np.vstack([p_r, p_em, brake])


def guess_speeds_mps(nodes_m: np.ndarray, grade: np.ndarray, headwind: np.ndarray, p: Params,
                     x_initial: np.ndarray) -> np.ndarray:
    """The initial guess's speed on each interval (N), m/s, without its fatigue state (whose
    step-by-step integration is most of the guess's time on a road of 15,000 cells)."""
    return _guess_ride(nodes_m, grade, headwind, p, x_initial)[0]


def _guess_ride(nodes_m: np.ndarray, grade: np.ndarray, headwind: np.ndarray, p: Params,
                x_initial: np.ndarray) -> tuple[np.ndarray, ...]:
    """The guess's speed, rider power, motor power, brake, time on each interval (N) and
    SOC at the nodes (N+1)."""
    lim, motor = p.limits, p.motor
    omega = p.drivetrain.preferred_cadence_radps
    rider = rider_model(p)
    p_sustain = rider.sustainable_power_w(omega)
    p_r = np.full_like(grade, min(GUESS_RIDER_FRACTION * p_sustain, p.rider.p_max_w))
    dx = np.diff(nodes_m)
    gain = motor.p_motoring_max_w / GUESS_ASSIST_SPAN

    drive = motor_model(p)
    v_rider = steady_speed_mps(drive_power_w(p_r, 0.0, p), grade, headwind, p)  # no motor

    def ride(g0: float) -> tuple[np.ndarray, ...]:
        p_em = np.clip(gain * (grade - g0), 0.0, motor.p_motoring_max_w)
        # within the motor's limits (an e-bike's cut-off, assist ratio) at the speeds ridden
        p_em = np.minimum(p_em, drive.motoring_limit_w(v_rider, p_r))
        v = steady_speed_mps(drive_power_w(p_r, p_em, p), grade, headwind, p)
        p_em = np.minimum(p_em, drive.motoring_limit_w(v, p_r))
        v = steady_speed_mps(drive_power_w(p_r, p_em, p), grade, headwind, p)
        too_fast = v > lim.v_max_mps
        v = np.clip(v, max(lim.v_min_mps, GUESS_MIN_SPEED_MPS), lim.v_max_mps)
        # At the speed limit: keep pedalling, regenerate what is not needed, brake the rest.
        need_w = resistance_force_n(v, grade, headwind, p) * v
        regen = np.clip(need_w - drive_power_w(p_r, 0.0, p), -motor.p_regen_max_w,
                        motor.p_motoring_max_w)
        p_em = np.where(too_fast, regen, p_em)
        brake = np.where(too_fast, np.maximum((drive_power_w(p_r, p_em, p) - need_w) / v, 0.0),
                         0.0)
        dt = dx / v
        dsoc = dsoc_dt_per_s(battery_power_w(p_em, p), p) * dt
        soc = x_initial[2] + np.concatenate([[0.0], np.cumsum(dsoc)])
        return v, p_em, brake, dt, soc

    lo, hi = -1.0, 1.0  # g0 = 1: no assist at all; g0 = -1: full assist everywhere
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        if np.min(ride(mid)[4]) < GUESS_SOC_RESERVE:
            lo = mid
        else:
            hi = mid
    v, p_em, brake, dt, soc = ride(hi)
    return v, p_r, p_em, brake, dt, soc
