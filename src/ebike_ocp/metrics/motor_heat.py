"""The motor's heat on a plan or a ride (issue 23, item 4): plan.csv's ``motor_temp_c`` and
summary.json's ``motor_temp_max_c``, ``motor_temp_limit_c`` and ``motor_heat``.

A method that carries the motor's temperature (the NLP for a motor whose heat can bind, the
simulator always) writes its own ``motor_temp_c`` and says how in ``summary["motor_heat_how"]``;
its plan already respects the derate. For any other plan (the DP, the NLP of a motor whose heat
cannot bind) the thermal model (``model.motor_thermal``) is evaluated on the plan's motor power
after the plan is made, and summary.json says the method does not model it, with how long and
how far the plan's assist is above the drive's derate onset. A motor without a continuous rating
(``p_rated_w`` 0) gets none, nor does a bicycle whose motor can neither motor nor regenerate.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model.motor import no_drive
from ebike_ocp.model.motor_thermal import derate_factor, temperature_series_c
from ebike_ocp.params.motor_thermal import (
    DEFAULT_MOTOR_THERMAL,
    FIELDS,
    SOURCES,
    MotorThermal,
)

NOT_MODELLED = ("not modelled by the method: the temperature is evaluated on the plan's motor "
                "power afterwards (the method does not carry it, nor derate the motor)")

CANNOT_BIND = ("evaluated on the plan's motor power afterwards; no method needs it as a state: the "
               "motor's peak ({peak:.0f} W) is at most its continuous rating ({rated:.0f} W), so "
               "from ambient its windings stay below the derate onset")


def motor_heat(time_s: np.ndarray, p_em_w: np.ndarray, p_rated_w: float,
               th: MotorThermal = DEFAULT_MOTOR_THERMAL, *, temp_c: np.ndarray | None = None,
               how: str | None = None) -> tuple[np.ndarray, dict[str, Any]]:
    """The temperature at each row, degC, and summary.json's figures. ``temp_c``: the
    method's own temperatures (it modelled the heat, ``how``); else evaluated here."""
    t = np.asarray(time_s, dtype=float)
    modelled = temp_c is not None
    temp = (np.asarray(temp_c, dtype=float) if modelled
            else temperature_series_c(t, p_em_w, p_rated_w, th))
    dt = np.diff(t)
    hot = temp[:-1] > th.derate_start_c + 1e-6
    worst = float(np.min(derate_factor(temp, th)))
    i = int(np.argmax(temp))
    info: dict[str, Any] = {
        "motor_temp_max_c": float(temp[i]),
        "motor_temp_limit_c": th.derate_start_c,
        "motor_heat": {
            "modelled": modelled,
            "how": how if modelled else NOT_MODELLED,
            "p_rated_w": p_rated_w,
            "max_at_time_s": float(t[i]),
            "time_above_derate_s": float(np.sum(dt[hot])),
            "least_derate_factor": worst,
            "exceeds_derate": bool(temp[i] > th.derate_start_c + 1e-6),
            "parameters": th.to_dict(),
            "sources": SOURCES,
        },
    }
    if temp[i] > th.derate_start_c + 1e-6:
        what = ("so the plan's motor power is derated to at most "
                f"{worst:.0%} of peak there, as the drive would" if modelled else
                f"the drive would cut its power to {worst:.0%} of peak, which the plan does "
                "not model")
        info["motor_heat"]["statement"] = (
            f"the plan's assist heats the motor to {temp[i]:.0f} degC, above its derate onset "
            f"({th.derate_start_c:.0f} degC) for {np.sum(dt[hot]) / 60:.0f} min: {what}")
    return temp, info


def thermal_from_dict(motor: dict[str, Any]) -> MotorThermal:
    """The thermal model of a motor section as summary.json's ``params`` holds it (the default
    figures for any field it lacks)."""
    return MotorThermal(**{k: float(motor.get(f, getattr(DEFAULT_MOTOR_THERMAL, k)))
                           for k, f in FIELDS.items()})


def attach_motor_heat(table: Any, summary: dict) -> Any:
    """``table`` with ``motor_temp_c``, and ``summary`` with the heat figures (in place), for a
    motor with a continuous rating in ``summary["params"]["motor"]``; else ``table`` as is. A
    table that already has ``motor_temp_c`` was made by a method that modelled the heat
    (``summary["motor_heat_how"]`` says how)."""
    motor = (summary.get("params") or {}).get("motor", {})
    rated = motor.get("p_rated_w")
    how = summary.pop("motor_heat_how", None)
    if not rated or not np.isfinite(rated) or rated <= 0 or len(table) < 2:
        return table
    peak = motor.get("p_motoring_max_w", np.inf)
    if no_drive(peak, motor.get("p_regen_max_w", np.inf)):
        return table  # a bicycle without a motor: no current, no heat to speak of
    own = table["motor_temp_c"].to_numpy() if "motor_temp_c" in table else None
    temp, info = motor_heat(table["time_s"].to_numpy(), table["p_em_w"].to_numpy(), rated,
                            thermal_from_dict(motor), temp_c=own,
                            how=how or "modelled by the method")
    if own is None and peak <= rated:
        info["motor_heat"]["how"] = CANNOT_BIND.format(peak=peak, rated=rated)
    summary.update(info)
    return table.assign(motor_temp_c=np.round(temp, 3))
