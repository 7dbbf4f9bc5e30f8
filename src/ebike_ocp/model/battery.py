"""The battery (Eq. 6) and the motor's efficiency between wheel and battery."""

from __future__ import annotations

from typing import Any

from ebike_ocp.model.backend import sqrt, tanh
from ebike_ocp.params import Params

SECONDS_PER_HOUR = 3600.0


def battery_power_w(p_em_w: Any, p: Params) -> Any:
    """Battery power, W (> 0 discharging), for the motor's power at the wheel ``p_em_w``.

    P_batt = P_EM / eta when motoring and P_EM * eta when generating, joined smoothly:
    P (a + b tanh(P / w)) with a = (1/eta + eta) / 2, b = (1/eta - eta) / 2 and
    w = ``motor.efficiency_smoothing_w``. It is exact at P = 0 and for |P| >> w; the largest
    error, near |P| = w, is about 0.24 b w (0.8 W at the default 20 W and eta = 0.85). A sharp
    switch (w -> 0) makes IPOPT crawl wherever the optimal motor power is near zero.
    """
    eta = p.motor.efficiency
    w = p.motor.efficiency_smoothing_w
    return p_em_w * (0.5 * (1.0 / eta + eta) + 0.5 * (1.0 / eta - eta) * tanh(p_em_w / w))


def battery_current_a(p_batt_w: Any, p: Params) -> Any:
    """Current, A (> 0 discharging), that delivers ``p_batt_w`` at the terminals (Eq. 6):
    I = (V_oc - sqrt(V_oc^2 - 4 R P)) / (2 R)."""
    b = p.battery
    v_oc, r = b.open_circuit_voltage_v, b.internal_resistance_ohm
    return (v_oc - sqrt(v_oc * v_oc - 4.0 * r * p_batt_w)) / (2.0 * r)


def capacity_c(p: Params) -> float:
    """Battery capacity, coulomb."""
    return p.battery.capacity_ah * SECONDS_PER_HOUR


def energy_capacity_j(p: Params) -> float:
    """Nominal energy content, J: V_oc times capacity."""
    return p.battery.open_circuit_voltage_v * capacity_c(p)


def dsoc_dt_per_s(p_batt_w: Any, p: Params) -> Any:
    """dSOC/dt, 1/s (Eq. 6): falls when discharging."""
    return -battery_current_a(p_batt_w, p) / capacity_c(p)


def max_battery_power_w(p: Params) -> float:
    """Largest terminal power Eq. 6 admits, W: V_oc^2 / (4 R)."""
    b = p.battery
    return b.open_circuit_voltage_v**2 / (4.0 * b.internal_resistance_ohm)
