"""The battery (Eq. 6) and the motor's efficiency between wheel and battery."""

from __future__ import annotations

from typing import Any

from ebike_ocp.model.backend import fmax, sqrt
from ebike_ocp.params import Params

SECONDS_PER_HOUR = 3600.0


def battery_power_split_w(p_motoring_w: Any, p_generating_w: Any, p: Params) -> Any:
    """Battery power, W (> 0 discharging), of a motor delivering ``p_motoring_w`` >= 0 to the
    wheel or taking ``p_generating_w`` >= 0 from it: P_mot / eta - eta P_gen.

    Linear in both, which is how the NLP carries the motor (two non-negative controls, never
    both positive at an optimum: using both at once only wastes battery energy).
    """
    eta = p.motor.efficiency
    return p_motoring_w / eta - eta * p_generating_w


def battery_power_w(p_em_w: Any, p: Params) -> Any:
    """Battery power, W (> 0 discharging), for the motor's power at the wheel ``p_em_w``
    (> 0 assist, < 0 regeneration): P_EM / eta when motoring, eta P_EM when generating."""
    return battery_power_split_w(fmax(p_em_w, 0.0), fmax(-p_em_w, 0.0), p)


def wheel_power_for_battery_w(p_batt_w: Any, p: Params) -> Any:
    """The motor's power at the wheel, W (> 0 assist, < 0 regeneration), whose battery power
    is ``p_batt_w`` (> 0 discharging): the inverse of :func:`battery_power_w`."""
    eta = p.motor.efficiency
    return eta * fmax(p_batt_w, 0.0) - fmax(-p_batt_w, 0.0) / eta


def battery_power_for_current_w(i_a: Any, p: Params) -> Any:
    """Terminal power, W (> 0 discharging), that draws current ``i_a`` (Eq. 6 solved for the
    power: P = V_oc I - R I^2); the inverse of :func:`battery_current_a` below the current of
    the largest power, V_oc / 2R, and for every charging current."""
    b = p.battery
    return b.open_circuit_voltage_v * i_a - b.internal_resistance_ohm * i_a * i_a


def battery_power_for_soc_rate_w(dsoc_dt_per_s: Any, p: Params) -> Any:
    """Terminal power, W (> 0 discharging), at which the charge changes by ``dsoc_dt_per_s``
    (1/s, > 0 charging): the inverse of :func:`dsoc_dt_per_s`."""
    return battery_power_for_current_w(-dsoc_dt_per_s * capacity_c(p), p)


def battery_current_a(p_batt_w: Any, p: Params) -> Any:
    """Current, A (> 0 discharging), that delivers ``p_batt_w`` at the terminals (Eq. 6):
    I = (V_oc - sqrt(V_oc^2 - 4 R P)) / (2 R)."""
    b = p.battery
    v_oc, r = b.open_circuit_voltage_v, b.internal_resistance_ohm
    return (v_oc - sqrt(v_oc * v_oc - 4.0 * r * p_batt_w)) / (2.0 * r)


def battery_loss_w(p_batt_w: Any, p: Params) -> Any:
    """Resistive loss inside the battery, W: R I^2 at terminal power ``p_batt_w``."""
    i = battery_current_a(p_batt_w, p)
    return p.battery.internal_resistance_ohm * i * i


def battery_chemical_power_w(p_batt_w: Any, p: Params) -> Any:
    """Power drawn from the cells' chemistry, W: V_oc I (terminal power plus the loss)."""
    return p.battery.open_circuit_voltage_v * battery_current_a(p_batt_w, p)


def capacity_c(p: Params) -> float:
    """Battery capacity, coulomb."""
    return p.battery.capacity_ah * SECONDS_PER_HOUR


def energy_capacity_j(p: Params) -> float:
    """Nominal energy content, J: V_oc times capacity."""
    return p.battery.open_circuit_voltage_v * capacity_c(p)


def dsoc_dt_per_s(p_batt_w: Any, p: Params) -> Any:
    """dSOC/dt, 1/s (Eq. 6): falls when discharging."""
    return -battery_current_a(p_batt_w, p) / capacity_c(p)
