"""A cheap, vectorised ride that seeds IPOPT: steady speeds under even pacing.

The rider holds 90 % of the power they can sustain at the preferred cadence, the motor adds a
constant assist sized to spend most of the battery over the estimated ride time, and on each
segment the bicycle rides at the steady speed of that power (clamped to the speed limits, the
rider pedalling and the motor regenerating or braking where the limit is reached). SOF and SOC
follow from integrating the model along the resulting times. The guess need not be feasible;
it only has to put IPOPT in the right neighbourhood.
"""

from __future__ import annotations

import numpy as np

from ebike_ocp.model import (
    aero_force_n,
    battery_power_w,
    crank_power_w,
    dsoc_dt_per_s,
    dsof_dt_per_s,
    energy_capacity_j,
    pedal_force_n,
    road_force_n,
    smooth_cadence_radps,
    sustainable_pedal_force_n,
)
from ebike_ocp.params import Params

GUESS_RIDER_FRACTION = 0.9  # of the sustainable power: a margin for the fatigue limit
GUESS_BATTERY_FRACTION = 0.8  # of the battery's energy spent by the constant assist


def steady_speed_mps(
    p_wheel_w: np.ndarray, grade: np.ndarray, headwind: np.ndarray, p: Params
) -> np.ndarray:
    """Speed at which wheel power balances drag and road force (vectorised Newton), m/s.

    Starts above any physical root and descends onto the largest one of
    F_aero(v) v + F_road v - P = 0.
    """
    f_road = road_force_n(grade, p)
    v = np.full(np.shape(grade), 30.0)
    for _ in range(40):
        f_aero = aero_force_n(v, headwind, p)
        dv_eps = 1e-4
        f_res = (f_aero + f_road) * v - p_wheel_w
        df = ((aero_force_n(v + dv_eps, headwind, p) + f_road) * (v + dv_eps) - f_res - p_wheel_w)
        df = np.maximum(df / dv_eps, 1e-3)
        v = np.maximum(v - f_res / df, 0.05)
    return v


def initial_guess(
    nodes_m: np.ndarray,
    grade: np.ndarray,
    headwind: np.ndarray,
    p: Params,
    x_initial: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """States at the nodes (3 x N+1) and controls (3 x N), physical units."""
    lim = p.limits
    eta_g = p.bike.drivetrain_efficiency
    omega = p.drivetrain.preferred_cadence_radps
    p_rider = GUESS_RIDER_FRACTION * crank_power_w(sustainable_pedal_force_n(omega, p), omega, p)
    p_rider = min(p_rider, p.rider.p_max_w)
    dx = np.diff(nodes_m)

    # Estimate the ride time without assist to size a constant assist.
    v_plain = np.clip(steady_speed_mps(eta_g * p_rider, grade, headwind, p), lim.v_min_mps,
                      lim.v_max_mps)
    t_est = float(np.sum(dx / v_plain))
    usable_j = GUESS_BATTERY_FRACTION * x_initial[2] * energy_capacity_j(p) * p.motor.efficiency
    p_assist = min(p.motor.p_motoring_max_w, usable_j / max(t_est, 1.0))

    p_em = np.full_like(grade, p_assist)
    p_r = np.full_like(grade, p_rider)
    v = steady_speed_mps(eta_g * p_r + p_em, grade, headwind, p)
    too_fast = v > lim.v_max_mps
    v = np.clip(v, max(lim.v_min_mps, 1.5), lim.v_max_mps)
    # At the speed limit: keep pedalling, regenerate what is not needed, brake the rest.
    need_w = (aero_force_n(v, headwind, p) + road_force_n(grade, p)) * v
    regen = np.clip(need_w - eta_g * p_r, -p.motor.p_regen_max_w, p.motor.p_motoring_max_w)
    p_em = np.where(too_fast, regen, p_em)
    brake = np.where(too_fast, np.maximum((eta_g * p_r + p_em - need_w) / v, 0.0), 0.0)

    dt = dx / v
    cadence = smooth_cadence_radps(v, p)
    f_pedal = pedal_force_n(p_r, cadence, p)
    sof = np.empty(len(nodes_m))
    sof[0] = x_initial[1]
    for i in range(len(dt)):  # dSOF/dt is affine in SOF at a fixed force: a cheap explicit step
        sof[i + 1] = np.clip(sof[i] + dt[i] * dsof_dt_per_s(sof[i], f_pedal[i], p.rider), 0, 1)
    dsoc = dsoc_dt_per_s(battery_power_w(p_em, p), p) * dt
    soc = np.clip(x_initial[2] + np.concatenate([[0.0], np.cumsum(dsoc)]), 0.02, 1.0)

    v_nodes = np.concatenate([[x_initial[0]], v])
    states = np.vstack([v_nodes, sof, soc])
    controls = np.vstack([p_r, p_em, brake])
    return states, controls
