"""The motor's heat on a plan or a ride (issue 23, item 4): plan.csv's ``motor_temp_c`` and
summary.json's ``motor_temp_max_c``, ``motor_temp_limit_c`` and ``motor_heat``.

The thermal model (``model.motor_thermal``) is evaluated on the plan's motor power after the
plan is made: no method models it yet (the NLP, the DP and the simulator do not carry the state),
and summary.json says so, with how long and how far the plan's assist is above the drive's
derate onset. A motor without a continuous rating (``p_rated_w`` 0) gets none.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model.motor_thermal import derate_factor, temperature_series_c
from ebike_ocp.params.motor_thermal import DEFAULT_MOTOR_THERMAL, SOURCES, MotorThermal

NOT_MODELLED = ("not modelled by the method: the temperature is evaluated on the plan's motor "
                "power afterwards (the NLP, the DP and the simulator do not yet carry it, nor "
                "derate the motor)")


def motor_heat(time_s: np.ndarray, p_em_w: np.ndarray, p_rated_w: float,
               th: MotorThermal = DEFAULT_MOTOR_THERMAL) -> tuple[np.ndarray, dict[str, Any]]:
    """The temperature at each row, degC, and summary.json's figures."""
    t = np.asarray(time_s, dtype=float)
    temp = temperature_series_c(t, p_em_w, p_rated_w, th)
    dt = np.diff(t)
    hot = temp[:-1] > th.derate_start_c
    worst = float(np.min(derate_factor(temp, th)))
    i = int(np.argmax(temp))
    info: dict[str, Any] = {
        "motor_temp_max_c": float(temp[i]),
        "motor_temp_limit_c": th.derate_start_c,
        "motor_heat": {
            "modelled": False,
            "how": NOT_MODELLED,
            "p_rated_w": p_rated_w,
            "max_at_time_s": float(t[i]),
            "time_above_derate_s": float(np.sum(dt[hot])),
            "least_derate_factor": worst,
            "exceeds_derate": bool(temp[i] > th.derate_start_c),
            "parameters": th.to_dict(),
            "sources": SOURCES,
        },
    }
    if temp[i] > th.derate_start_c:
        info["motor_heat"]["statement"] = (
            f"the plan's assist heats the motor to {temp[i]:.0f} degC, above its derate onset "
            f"({th.derate_start_c:.0f} degC) for {np.sum(dt[hot]) / 60:.0f} min: the drive "
            f"would cut its power to {worst:.0%} of peak, which the plan does not model")
    return temp, info


def attach_motor_heat(table: Any, summary: dict) -> Any:
    """``table`` with ``motor_temp_c``, and ``summary`` with the heat figures (in place), for a
    motor with a continuous rating in ``summary["params"]["motor"]``; else ``table`` as is."""
    rated = (summary.get("params") or {}).get("motor", {}).get("p_rated_w")
    if not rated or not np.isfinite(rated) or rated <= 0 or len(table) < 2:
        return table
    temp, info = motor_heat(table["time_s"].to_numpy(), table["p_em_w"].to_numpy(), rated)
    summary.update(info)
    return table.assign(motor_temp_c=np.round(temp, 3))
