"""Energy accounts of a ride: battery energy against the SOC change of Eq. 6, rider work.

Works on a plan's table (controls held from each row to the next, over the time between them)
or on a simulator's step log (which carries each step's ``dt_s``). The battery check: the charge
drawn is the integral of the current I(P_batt) of Eq. 6, so V_oc C (SOC_0 - SOC_end) must equal
the integral of V_oc I dt = the terminal energy (integral of P_batt dt) plus the resistive loss
(integral of R I^2 dt). A plan whose SOC column does not follow from its battery power breaks it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ebike_ocp.model import battery_loss_w, energy_capacity_j
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan

J_PER_WH = 3600.0


@dataclass(frozen=True)
class EnergyAccount:
    """Energies in Wh; ``battery_residual_rel`` is the mismatch relative to the pack's energy."""

    rider_work_wh: float
    motor_work_wh: float
    battery_terminal_wh: float
    battery_loss_wh: float
    battery_from_soc_wh: float
    battery_residual_wh: float
    battery_residual_rel: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def energy_account(
    ride: Plan | pd.DataFrame, params: Params, *, soc_final: float | None = None
) -> EnergyAccount:
    """The energy account of a plan or of a step log (``soc_final``: SOC after the last step,
    needed for a log, whose rows hold each step's starting state)."""
    table = ride.table if isinstance(ride, Plan) else ride
    soc = table["soc"].to_numpy(float)
    if "dt_s" in table.columns:
        dt = table["dt_s"].to_numpy(float)
        sl = slice(None)
        soc_end = float(soc[-1] if soc_final is None else soc_final)
    else:
        dt = np.diff(table["time_s"].to_numpy(float))
        sl = slice(0, len(dt))
        soc_end = float(soc[-1])
    p_batt = table["p_batt_w"].to_numpy(float)[sl]
    p_rider = table["p_rider_w"].to_numpy(float)[sl]
    p_em = table["p_em_w"].to_numpy(float)[sl]
    terminal = float(np.sum(p_batt * dt))
    loss = float(np.sum(np.asarray(battery_loss_w(p_batt, params), dtype=float) * dt))
    pack = energy_capacity_j(params)
    from_soc = (float(soc[0]) - soc_end) * pack
    residual = from_soc - (terminal + loss)
    return EnergyAccount(
        rider_work_wh=float(np.sum(p_rider * dt)) / J_PER_WH,
        motor_work_wh=float(np.sum(p_em * dt)) / J_PER_WH,
        battery_terminal_wh=terminal / J_PER_WH,
        battery_loss_wh=loss / J_PER_WH,
        battery_from_soc_wh=from_soc / J_PER_WH,
        battery_residual_wh=residual / J_PER_WH,
        battery_residual_rel=abs(residual) / pack,
    )
