"""The motor's heat (issue 23, item 4): the thermal model against hand values, CasADi against
numpy, and the trace every plan gets (evaluated on the plan, said so)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.metrics.motor_heat import attach_motor_heat
from ebike_ocp.model.motor_thermal import (
    derate_factor,
    dtemp_dt_k_per_s,
    steady_temperature_c,
    temperature_series_c,
)
from ebike_ocp.params.motor_thermal import DEFAULT_MOTOR_THERMAL as TH
from ebike_ocp.params.motor_thermal import MotorThermal


def test_the_rating_settles_at_the_derate_onset_and_the_step_is_exponential() -> None:
    assert steady_temperature_c(250.0, 250.0, TH) == pytest.approx(75.0)
    assert steady_temperature_c(-100.0, 250.0, TH) == pytest.approx(25.0)  # regen: no heat
    # 380 W from a 250 W motor (issue 23's EU pedelec): settles at 25 + 50 x 1.52^2 = 140.5
    assert steady_temperature_c(380.0, 250.0, TH) == pytest.approx(25 + 50 * (380 / 250) ** 2)
    # after one time constant 1 - 1/e of the way there
    t = np.array([0.0, TH.time_constant_s, 10 * TH.time_constant_s])
    temp = temperature_series_c(t, np.full(3, 250.0), 250.0, TH)
    assert temp[1] == pytest.approx(25.0 + 50.0 * (1 - np.exp(-1)))
    assert temp[2] == pytest.approx(75.0, abs=0.01)
    assert derate_factor(np.array([70.0, 80.0, 90.0]), TH).tolist() == [1.0, 0.5, 0.0]


def test_casadi_and_numpy_agree() -> None:
    x, p = ca.SX.sym("T"), ca.SX.sym("P")
    f = ca.Function("f", [x, p], [dtemp_dt_k_per_s(x, p, 250.0, TH)])
    for temp, power in ((30.0, 300.0), (80.0, 0.0), (60.0, -50.0)):
        assert float(f(temp, power)) == pytest.approx(
            float(dtemp_dt_k_per_s(temp, power, 250.0, TH)), rel=1e-12)


def test_bad_thermal_parameters() -> None:
    with pytest.raises(InputError, match="rise"):
        MotorThermal(derate_start_c=90.0)
    with pytest.raises(InputError, match="time_constant_s"):
        MotorThermal(time_constant_s=0.0)


def test_a_plan_above_the_rating_gets_its_trace_and_a_statement() -> None:
    t = np.arange(0.0, 3601.0, 60.0)
    table = pd.DataFrame({"time_s": t, "p_em_w": np.full(t.size, 380.0)})
    summary = {"params": {"motor": {"p_rated_w": 250.0}}}
    out = attach_motor_heat(table, summary)
    assert "motor_temp_c" in out and summary["motor_temp_limit_c"] == 75.0
    assert summary["motor_temp_max_c"] > 75.0 and summary["motor_heat"]["exceeds_derate"]
    assert not summary["motor_heat"]["modelled"] and "derate" in summary["motor_heat"][
        "statement"]
    cool = {"params": {"motor": {"p_rated_w": 250.0}}}
    attach_motor_heat(table.assign(p_em_w=200.0), cool)
    assert cool["motor_temp_max_c"] < 75.0 and "statement" not in cool["motor_heat"]


def test_every_class_has_sourced_thermal_figures_and_they_are_validated() -> None:
    from ebike_ocp.model.motor_thermal import heat_can_bind
    from ebike_ocp.params import Params
    from ebike_ocp.params.ebike import EBIKE_CLASSES

    for name, c in EBIKE_CLASSES.items():
        for f in ("thermal_ambient_c", "thermal_derate_start_c", "thermal_cutoff_c",
                  "thermal_time_constant_s"):
            assert c.sources[f"motor.{f}"], (name, f)
        assert "assumption" in c.sources["motor.thermal_time_constant_s"]
        # the heat can bind only where the peak is above the continuous rating
        assert heat_can_bind(c.motor) == (c.motor.p_motoring_max_w > c.motor.p_rated_w)
    assert heat_can_bind(EBIKE_CLASSES["eu-pedelec"].motor)
    assert not heat_can_bind(EBIKE_CLASSES["paper"].motor)
    with pytest.raises(InputError, match="thermal_derate_start_c"):
        Params().replace(motor={"thermal_derate_start_c": 90.0})
    with pytest.raises(InputError, match="thermal_time_constant_s"):
        Params().replace(motor={"thermal_time_constant_s": 0.0})
