"""Where the DP finds no ride (dp/diagnosis.py): its message names the km, read from the
value function's inf values, whether every node is kept or only checkpoints."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.dp import DPSettings, StateGrid, backward, solve_route_dp
from ebike_ocp.dp.backward_pass import StageSolver
from ebike_ocp.dp.diagnosis import dead_node, explain_no_ride
from ebike_ocp.dp.store import ValueStore
from ebike_ocp.errors import InfeasibleError
from ebike_ocp.mesh import MeshInputs
from ebike_ocp.params import Params
from ebike_ocp.params.riders import RIDER_PRESETS
from ebike_ocp.routes import Route

COARSE = DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048, dx_m=125.0)


def _wall() -> MeshInputs:
    """6 stages of flat, 8 of 30 % (km 0.75-1.75), 4 of flat: 125 m stages."""
    grades = np.r_[np.zeros(6), np.full(8, 0.3), np.zeros(4)]
    nodes = np.arange(grades.size + 1) * 125.0
    return MeshInputs(nodes, np.r_[0.0, np.cumsum(grades * 125.0)], grades,
                      np.zeros(grades.size))


def _no_motor() -> Params:
    return RIDER_PRESETS["recreational"].apply(Params()).replace(
        motor={"p_motoring_max_w": 0.0})


def _store(mesh: MeshInputs, p: Params, every: int, settings: DPSettings = COARSE
           ) -> ValueStore:
    grid = StateGrid.build(settings, p)
    return ValueStore(StageSolver(mesh, grid, settings, p), every).run(lambda *a: None)


@pytest.mark.parametrize("every", [1, 3, 5, 18])
def test_the_last_node_nothing_rides_from_is_found_on_checkpoints_too(every: int) -> None:
    """The nodes from which no state reaches the finish are a prefix; its last node is the
    same read from every node or from checkpoints (one block recomputed), and lies on the
    wall."""
    mesh, p = _wall(), _no_motor()
    whole = backward(mesh, StateGrid.build(COARSE, p), COARSE, p)
    dead = [k for k in range(mesh.n_intervals + 1) if not np.isfinite(whole[k]).any()]
    assert dead and dead == list(range(dead[-1] + 1))  # a prefix
    assert dead_node(_store(mesh, p, every)) == dead[-1]
    assert 750.0 <= mesh.nodes_m[dead[-1]] < 1750.0


def test_the_message_names_the_km_and_the_grade_of_the_stage() -> None:
    mesh, p = _wall(), _no_motor()
    store = _store(mesh, p, 5)
    k = dead_node(store)
    assert k is not None
    text = explain_no_ride(store, StateGrid.build(COARSE, p), mesh, p)
    assert f"from km {mesh.nodes_m[k] / 1000:.2f} no state of the grid" in text
    assert "at 30.0 %" in text and "dp.dx_m" in text


def test_a_start_outside_what_reaches_the_finish_is_said_with_its_km() -> None:
    """A flat 2 km cannot end at SOC >= 0.9 from 0.5 (a rider pedalling into the regenerator
    gains some): every node has states that reach the finish, the start not."""
    flat = MeshInputs(np.arange(17) * 125.0, np.zeros(17), np.zeros(16), np.zeros(16))
    p = RIDER_PRESETS["trained-amateur"].apply(Params()).replace(initial={"soc": 0.5})
    settings = DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048, dx_m=125.0, soc_final_min=0.9)
    store = _store(flat, p, 1, settings)
    assert dead_node(store) is None
    text = explain_no_ride(store, StateGrid.build(settings, p), flat, p, 0.9)
    found = re.search(r"at km 0\.00 the finish is reached only with SOC in ([\d.]+)\.\.1\.00 "
                      r"\(the start has 0\.50\)", text)
    assert found is not None, text
    assert 0.5 < float(found.group(1)) <= 0.9
    assert "fewest at the finish (km 2.00), where the final-SOC bound" in text


def test_solve_route_dp_puts_a_certain_cause_first() -> None:
    """Called as a library (no up-front check): the speed floor's bound, then the DP's own."""
    x = np.array([0.0, 750.0, 1750.0, 2250.0])
    route = Route.from_profile(x, np.array([0.0, 0.0, 300.0, 300.0]), name="wall")
    with pytest.raises(InfeasibleError) as err:
        solve_route_dp(route, _no_motor(), COARSE)
    text = str(err.value)
    assert text.startswith("infeasible: from km ") and "power-duration curve" in text
    assert re.search(r"\[DP: no feasible ride on this grid: from km 1\.\d\d no state", text)


def test_the_dp_command_names_the_km_where_the_up_front_check_passes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The up-front bound knows nothing of a final-SOC bound: the DP's own message says
    where (km 0.00) and what the start lacks (exit 3, nothing written)."""
    route = tmp_path / "flat.csv"
    route.write_text("distance_m,elevation_m\n0,0\n1000,0\n2000,0\n")
    params = tmp_path / "p.toml"
    params.write_text("[initial]\nsoc = 0.5\n")
    out = tmp_path / "o"
    code = main(["dp", str(route), "--params", str(params), "--soc-final", "0.9", "--dv",
                 "0.88", "--dsof", "0.084", "--dsoc", "0.048", "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 3 and err.count("\n") == 1, err
    assert "DP: no feasible ride from the initial state" in err
    assert "at km 0.00 the finish is reached only with SOC in" in err
    assert "(--soc-final 0.9)" in err and not out.exists()


def test_a_forward_ride_beyond_the_fatigue_limit_is_refused_where_it_happens() -> None:
    """1.2 km at 15 % without a motor from half a battery: the value function (clipped at SOF
    1) let the forward pass ride on to SOF 11 before any stage had no control; a ride that
    ends a stage beyond SOF 1 (by more than dp.solve.SOF_OVERSHOOT) is now refused there."""
    route = Route.from_profile(np.array([0.0, 300.0, 1500.0, 1800.0]),
                               np.array([0.0, 0.0, 180.0, 180.0]), name="ramp", step_m=10.0)
    p = _no_motor().replace(initial={"soc": 0.5})
    # (since the ride's RK4 steps are halved where they blew up at walking pace,
    # model.integrate.MAX_STEP_SPEED_CHANGE, the ride stops at the stage with no control left)
    with pytest.raises(InfeasibleError, match=r"beyond his fatigue limit \(SOF |no feasible "
                       r"control at") as err:
        solve_route_dp(route, p, DPSettings(dv_mps=0.2))
    km = [float(x) for x in re.findall(r"(?:between|control at) (\d+\.\d+)(?: and "
                                       r"(\d+\.\d+))? km", str(err.value))[0] if x]
    assert 0.3 < km[0] <= km[-1] <= 1.5  # on the ramp
