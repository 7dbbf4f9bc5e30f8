"""The motor's temperature in the MPC: the drive reports it (the simulator's windings, in the
observation), each re-plan starts from it where the NLP carries T_m, and an MPC ride's
summary reports the heat as a simulated plan's does."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.mpc import SCENARIOS, MpcConfig
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.receding import ShrinkingHorizonPlanner
from ebike_ocp.params import Params
from ebike_ocp.params.ebike import with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings
from ebike_ocp.studies.closed_loop import run_mpc

NO_WALL_LIMIT_S = 3600.0


@pytest.fixture(scope="module")
def eu_params() -> Params:
    """The EU pedelec (570 W peak, 250 W rated: its heat binds) and the default rider."""
    return with_ebike(load_rider("trained-amateur").apply(Params()), "eu-pedelec")


def test_replan_starts_from_the_measured_winding_temperature(short_climb: Route,
                                                             eu_params: Params) -> None:
    planner = ShrinkingHorizonPlanner(short_climb, eu_params, OcpSettings(dx_m=250.0),
                                      max_wall_time_s=NO_WALL_LIMIT_S, max_iter=500)
    first = planner.initial_plan()
    assert first.plan.converged and planner.transcription.n_states == 4
    node = 8
    table = first.plan.table
    state = table[["v_mps", "sof", "soc"]].to_numpy(float)[node]
    # the plan's windings are far below the derate onset there; the drive says 74 degC
    assert float(table["motor_temp_c"].iloc[node]) < 60.0
    hot = 74.0
    rp = planner.replan(node, np.append(state, hot))
    assert rp.converged
    temp = rp.plan.column("motor_temp_c")
    assert temp[node] == pytest.approx(hot, abs=1e-6)
    # hotter windings: the drive's derate leaves less assist for the rest of the climb
    assist = rp.plan.column("p_em_w")[node:-1]
    assert assist.mean() < first.plan.column("p_em_w")[node:-1].mean() - 5.0
    # a temperature no one measured (NaN): the last plan's at the node
    again = planner.replan(node, np.append(state, math.nan))
    assert again.converged
    assert again.plan.column("motor_temp_c")[node] == pytest.approx(
        float(rp.plan.column("motor_temp_c")[node]), abs=1e-6)


def test_measured_temperature_is_dropped_where_the_nlp_has_none(short_climb: Route) -> None:
    """The paper's bike (800 W peak at 800 W rated: the heat cannot bind) has no T_m in its
    NLP: a reported temperature is dropped."""
    p = Params()
    planner = ShrinkingHorizonPlanner(short_climb, p, OcpSettings(dx_m=250.0),
                                      max_wall_time_s=NO_WALL_LIMIT_S)
    first = planner.initial_plan()
    assert planner.transcription.n_states == 3
    state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[5]
    a, b = planner.replan(5, np.append(state, 60.0)), planner.replan(5, state)
    assert a.converged and b.converged
    assert a.plan.travel_time_s == pytest.approx(b.plan.travel_time_s, rel=1e-9)


def test_every_replan_starts_at_the_plant_temperature(climb_route: Route,
                                                      eu_params: Params) -> None:
    """Under a headwind the plant heats faster than the plans expect: each re-plan's T_m at
    its start is the drive's (on the old plans' temperatures the plans were up to 8 K
    cooler than the plant on this climb)."""
    cfg = MpcConfig(dx_m=250.0, replan_every_m=1000.0, max_wall_time_s=NO_WALL_LIMIT_S)
    run = run_mpc(climb_route, eu_params, SCENARIOS["headwind"], cfg, SimSettings(dt_s=1.0))
    assert run.summary["status"] == "finished" and len(run.plans) > 10
    t = run.trace.table
    x, plant = t["distance_m"].to_numpy(float), t["motor_temp_c"].to_numpy(float)
    assert plant.max() > 75.0  # the climb heats the windings past the derate onset
    gaps = [abs(float(np.interp(x0, plan.column("distance_m"), plan.column("motor_temp_c")))
                - float(np.interp(x0, x, plant))) for x0, plan in run.plans[1:]]
    assert max(gaps) < 0.5  # the trace's 50 m rows against the re-plan's step


@pytest.mark.slow  # the command's closed loop over the climb, about 7 s
def test_mpc_summary_reports_the_motor_heat(tmp_path, capsys) -> None:
    out = tmp_path / "m"
    assert main(["mpc", "mt-tam-climb", "--ebike", "eu-pedelec", "--scenario", "headwind",
                 "--dx", "250", "--dt", "1.0", "--out", str(out), "-q"]) == 0
    s = json.loads((out / "summary.json").read_text())
    import pandas as pd

    trace = pd.read_csv(out / "plan.csv")
    # the same figures as `simulate` writes for a ridden plan (metrics.motor_heat)
    assert s["motor_temp_max_c"] == pytest.approx(trace["motor_temp_c"].max(), abs=1e-3)
    assert s["motor_temp_limit_c"] == 75.0
    assert s["motor_heat"]["modelled"] and "ridden by the simulator" in s["motor_heat"]["how"]
    assert s["motor_heat"]["exceeds_derate"] and "motor_heat_how" not in s
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("motor heat:")]
    assert len(line) == 1
    assert f"{s['counters']['motor_derated_steps']} steps" in line[0]
