"""The NLP respects the motor's heat (issue 23, item 4): with the EU pedelec (250 W rated, 570
W peak) the motor's temperature is a fourth state, the drive's linear derate a path constraint;
a motor at its rating keeps three states and the plan it had."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.model import motor_model
from ebike_ocp.model.motor_thermal import derate_factor, temperature_series_c, thermal_of
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route


def _climb() -> Route:
    """3 km at 9 %, flat 500 m either side."""
    return Route.from_profile([0.0, 500.0, 3500.0, 4000.0], [0.0, 0.0, 270.0, 270.0],
                              name="climb", step_m=10.0)


@pytest.fixture(scope="module")
def plans() -> dict:
    base = with_ebike(load_rider("trained-amateur").apply(Params()), "eu-pedelec")
    # a quick motor (tau 4 min) so that a 12-minute climb heats it past the onset
    hot = base.replace(motor={"thermal_time_constant_s": 240.0})
    free = hot.replace(motor={"p_rated_w": hot.motor.p_motoring_max_w})
    s = OcpSettings(dx_m=100.0)
    return {"hot": (hot, solve_route(_climb(), hot, s)), "free": (free, solve_route(_climb(),
                                                                                   free, s))}


def test_the_plan_respects_the_derate_and_its_temperature_is_the_models(plans: dict) -> None:
    p, res = plans["hot"]
    th = thermal_of(p.motor)
    t = res.plan.table
    assert res.transcription.n_states == 4
    temp = t["motor_temp_c"].to_numpy()
    assert temp.max() > th.derate_start_c  # the heat binds on this climb
    assert temp.max() <= th.cutoff_c + 1e-6
    # each row's delivered assist within the drive's derate at its start's temperature
    pem = t["p_em_w"].to_numpy()[:-1]
    assert np.all(pem <= p.motor.p_motoring_max_w * derate_factor(temp[:-1], th) + 0.5)
    # the NLP's T_m is the thermal model's on the plan's own motor power: exact steps on a
    # fine grid through each interval's collocation points (the speed linear in distance
    # between them, the interval's command faded by the cut-off at that speed)
    tr = res.transcription
    parts = tr.unpack(res.w)
    x_nodes = res.mesh.nodes_m
    tau = np.r_[0.0, tr.scheme.tau[1:]]
    xk = (x_nodes[:-1, None] + np.diff(x_nodes)[:, None] * tau).ravel()
    vk = np.column_stack([parts["nodes"][0, :-1], parts["collocation"][0].T]).ravel()
    xk, vk = np.append(xk, x_nodes[-1]), np.append(vk, parts["nodes"][0, -1])
    x_fine = np.linspace(0.0, x_nodes[-1], 40 * len(x_nodes) + 1)
    v_fine = np.interp(x_fine, xk, vk)
    t_fine = np.r_[0.0, np.cumsum(np.diff(x_fine) / (0.5 * (v_fine[1:] + v_fine[:-1])))]
    k = np.clip(np.searchsorted(x_nodes, x_fine, side="right") - 1, 0, len(x_nodes) - 2)
    p_fine = parts["controls"][1][k] * np.asarray(motor_model(p).command_fade(v_fine), float)
    exact = np.interp(t["distance_m"].to_numpy(), x_fine,
                      temperature_series_c(t_fine, p_fine, p.motor.p_rated_w, th))
    assert abs(exact.max() - temp.max()) < 1.0
    assert np.median(np.abs(exact - temp)) < 1.0 and np.max(np.abs(exact - temp)) < 2.5
    heat = res.plan.summary
    assert "a state of the NLP" in heat["motor_heat_how"]


def test_the_thermal_limit_costs_time_and_without_it_there_are_three_states(plans: dict) -> None:
    _, hot = plans["hot"]
    _, free = plans["free"]
    assert free.transcription.n_states == 3 and "motor_temp_c" not in free.plan.table
    assert hot.plan.summary["travel_time_s"] > free.plan.summary["travel_time_s"] + 1.0
