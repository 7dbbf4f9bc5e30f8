"""The state equations of the human-electric bicycle, in time and in distance.

State (v, SOF, SOC); controls rider crank power P_rider, motor power at the wheel P_EM
(> 0 assist, < 0 regeneration) and brake force F_b; road grade and headwind as inputs.
Eq. 1 with the rider's force at the ground eta_g P_rider / v and the motor's P_EM / v.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ebike_ocp.model.battery import battery_power_w, dsoc_dt_per_s
from ebike_ocp.model.fatigue import dsof_dt_per_s, dynamic_force_limit_n
from ebike_ocp.model.forces import resistance_force_n
from ebike_ocp.params import Params, Rider


class Rates(NamedTuple):
    """Time derivatives of the state: dv/dt m/s^2, dSOF/dt 1/s, dSOC/dt 1/s."""

    dv_dt: Any
    dsof_dt: Any
    dsoc_dt: Any


def acceleration_mps2(
    v_mps: Any, drive_force_n: Any, brake_n: Any, grade: Any, headwind_mps: Any, p: Params
) -> Any:
    """dv/dt, m/s^2 (Eq. 1), for a total propulsive force at the wheel ``drive_force_n``."""
    net = drive_force_n - resistance_force_n(v_mps, grade, headwind_mps, p) - brake_n
    return net / p.total_mass_kg


def drive_force_n(v_mps: Any, p_rider_w: Any, p_em_w: Any, p: Params) -> Any:
    """Propulsive force at the wheel, N, of crank power and motor power at speed v > 0."""
    return (p.bike.drivetrain_efficiency * p_rider_w + p_em_w) / v_mps


def time_rates(
    v_mps: Any,
    sof: Any,
    soc: Any,
    p_rider_w: Any,
    p_em_w: Any,
    brake_n: Any,
    f_pedal_n: Any,
    grade: Any,
    headwind_mps: Any,
    p: Params,
    p_batt_w: Any = None,
    rider: Rider | None = None,
) -> Rates:
    """Time derivatives of (v, SOF, SOC) for v > 0. ``f_pedal_n`` is the pedal force, which
    the caller derives from P_rider and the cadence of its drivetrain model; ``soc`` is
    carried for symmetry (Eq. 6 does not depend on it). ``p_batt_w`` defaults to
    ``battery_power_w(p_em_w)``; the NLP passes the power of its motor/generator split.
    ``rider`` defaults to ``p.rider`` (the NLP passes one whose k, R, MVC are parameters)."""
    del soc
    if p_batt_w is None:
        p_batt_w = battery_power_w(p_em_w, p)
    dv = acceleration_mps2(
        v_mps, drive_force_n(v_mps, p_rider_w, p_em_w, p), brake_n, grade, headwind_mps, p
    )
    return Rates(
        dv_dt=dv,
        dsof_dt=dsof_dt_per_s(sof, f_pedal_n, p.rider if rider is None else rider),
        dsoc_dt=dsoc_dt_per_s(p_batt_w, p),
    )


def force_limit_margin_n(sof: Any, cadence: Any, f_pedal_n: Any, p: Params) -> Any:
    """F_max - F_rider, N: >= 0 where the rider can deliver the force (Eq. 8)."""
    return dynamic_force_limit_n(sof, cadence, p.rider) - f_pedal_n
