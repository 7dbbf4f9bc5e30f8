"""The route solve's steps one at a time: the solver seam, the terrain-aware first mesh, the
audit's widening near the cap, the lifted W' balance, the settings that pick them."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.mesh import Road
from ebike_ocp.model import rider_model
from ebike_ocp.model.critical_power import dsof_dt_per_s
from ebike_ocp.ocp import OcpSettings, ipopt, solve_route
from ebike_ocp.ocp.first_mesh import TerrainWeights, terrain_nodes
from ebike_ocp.ocp.solve import _leading_up_to, interval_ref_times_s
from ebike_ocp.ocp.transcription import EXCESS_ROW
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route


def _cp_params() -> Params:
    return load_rider("trained-amateur").apply(Params())


def test_options_layer_defaults_rider_model_warm_start_and_overrides() -> None:
    cold = ipopt.options(rider_model="critical-power")
    assert cold["mu_strategy"] == "monotone" and cold["tol"] == ipopt.DEFAULT_OPTIONS["tol"]
    assert ipopt.options(rider_model="force-fatigue")["mu_strategy"] == "adaptive"
    warm = ipopt.options({"max_iter": 7}, rider_model="critical-power", warm=True)
    assert warm["warm_start_init_point"] == "yes" and warm["mu_init"] == 1e-6
    assert warm["max_iter"] == 7  # the caller's override wins


def test_a_motor_with_a_cut_off_warm_starts_at_a_larger_barrier() -> None:
    from ebike_ocp.ocp import OcpSettings
    from ebike_ocp.ocp.solve import solver_options
    from ebike_ocp.params import Params, with_ebike

    eu = with_ebike(Params(), "eu-pedelec")
    cold, warm = solver_options(eu, OcpSettings())
    assert warm["mu_init"] == ipopt.FADING_MOTOR_WARM_OPTIONS["mu_init"] == 1e-4
    assert cold == solver_options(Params(), OcpSettings())[0]  # a cold start as any bike's
    assert solver_options(Params(), OcpSettings())[1]["mu_init"] == 1e-6  # no cut-off
    mine = solver_options(eu, OcpSettings(ipopt={"mu_init": 1e-7}))[1]
    assert mine["mu_init"] == 1e-7  # the user's option wins


def test_status_of_reads_ipopt_statuses_once() -> None:
    assert ipopt.status_of("Solve_Succeeded") == "locally_optimal"
    assert ipopt.status_of("Solved_To_Acceptable_Level") == "acceptable"
    assert ipopt.status_of("Infeasible_Problem_Detected") == "infeasible"
    assert ipopt.status_of("Maximum_Iterations_Exceeded") == "failed"


def _hill_road() -> Road:
    """10 km at 10 m cells: 4 km flat, a 2 km climb at 8 %, 4 km descending at 3 %."""
    edges = np.arange(0.0, 10_001.0, 10.0)
    mid = 0.5 * (edges[:-1] + edges[1:])
    grade = np.where(mid < 4000, 0.0, np.where(mid < 6000, 0.08, -0.03))
    return Road(edges, grade, np.zeros_like(grade))


def test_terrain_mesh_is_denser_on_the_climb_and_keeps_its_bounds() -> None:
    road = _hill_road()
    nodes = terrain_nodes(road, _cp_params(), 80, min_dx_m=20.0, max_dx_m=400.0)
    h = np.diff(nodes)
    assert nodes[0] == 0.0 and nodes[-1] == road.edges_m[-1]
    assert np.all(h >= 20.0 - 1e-9) and np.all(h <= 400.0 + 1e-9)
    assert 60 <= len(h) <= 100
    assert np.all(np.isin(nodes, road.edges_m))  # cut at road cells' edges
    mid = 0.5 * (nodes[:-1] + nodes[1:])
    climb, flat = h[(mid > 4000) & (mid < 6000)], h[mid < 4000]
    assert np.mean(climb) < 0.85 * np.mean(flat)  # slower road (even assisted), shorter
    # the distance share alone gives a uniform mesh
    even = np.diff(terrain_nodes(road, _cp_params(), 50, min_dx_m=20.0, max_dx_m=400.0,
                                 weights=TerrainWeights(1.0, 0.0, 0.0)))
    assert np.ptp(even) <= 20.0 + 1e-9  # within a road cell either side


def test_near_cap_rows_widen_backwards_only() -> None:
    nodes = np.arange(0.0, 10_001.0, 500.0)  # 20 intervals of 500 m
    mask = np.zeros(20, bool)
    mask[10] = True  # the interval from 5,000 m
    wide = _leading_up_to(nodes, mask, 2000.0)
    assert np.flatnonzero(wide).tolist() == [6, 7, 8, 9, 10]
    assert not _leading_up_to(nodes, np.zeros(20, bool), 2000.0).any()


def test_numpy_w_prime_balance_has_the_exact_kink() -> None:
    r = _cp_params().rider
    cp = r.cp_w
    below, at, above = (dsof_dt_per_s(0.5, p, 0.0, r) for p in (cp - 1.0, cp, cp + 1.0))
    assert at == pytest.approx(0.0, abs=1e-15)  # no smoothing: at CP nothing is spent
    assert above == pytest.approx(1.0 / r.w_prime_j)  # pos(d) (1 - SOF) + d SOF, d = 1 W
    assert below == pytest.approx(-0.5 / r.w_prime_j)


@pytest.fixture(scope="module")
def cp_climb(climb_route: Route):
    p = _cp_params()
    return p, solve_route(climb_route, p, OcpSettings(dx_m=500.0, refine_rounds=0))


def test_the_lifted_excess_power_is_exact_at_the_optimum(cp_climb) -> None:
    p, res = cp_climb
    assert res.converged
    tr = res.transcription
    controls = tr.unpack(res.w)["controls"]
    elapsed = interval_ref_times_s(tr, res.mesh, res.w)
    d = np.asarray(rider_model(p).excess_power_w(controls[0], elapsed), float)
    e = controls[EXCESS_ROW]
    assert np.all(e >= -1e-6) and np.all(e - d >= -1e-3)
    # on its bound: e = max(P - P_c, 0) within a watt, wherever fatigue is not free
    assert np.max(np.abs(e - np.maximum(d, 0.0))) < 1.0
    groups = res.plan.summary["constraint_violation_by_group"]
    assert groups["rider excess power e >= P_rider - P_c"] < 1e-6


def test_settings_name_the_field_and_value_they_refuse() -> None:
    with pytest.raises(InputError, match=r"first_mesh.*'coarse'"):
        OcpSettings(first_mesh="coarse")
    with pytest.raises(InputError, match="terrain_weights"):
        OcpSettings(terrain_weights=(0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="terrain_min_dx_m"):
        OcpSettings(terrain_min_dx_m=600.0, terrain_max_dx_m=500.0)
    acc = OcpSettings.accurate(dx_m=250.0)
    assert acc.refine_off_speed and acc.measure_secondary_cost and acc.first_mesh == "uniform"
    assert acc.dx_m == 250.0
    default = OcpSettings()
    assert not default.refine_off_speed and not default.measure_secondary_cost
    assert default.first_mesh == "terrain"


@pytest.mark.parametrize("solver", ["no-such", "ma57"])
def test_an_option_ipopt_refuses_is_bad_input_not_a_failed_solve(short_climb: Route,
                                                                 solver: str) -> None:
    """An option IPOPT refuses when the solver is made (an unknown name) or when it runs (a
    linear solver the wheel lacks: its Invalid_Option left the counters unset, and the solve
    was reported infeasible after 23,687,824 iterations, exit 3): one line naming the
    settings, InputError (exit 2)."""
    with pytest.raises(InputError, match=r"Invalid_Option.*OcpSettings\.ipopt"):
        solve_route(short_climb, Params(), OcpSettings(ipopt={"linear_solver": solver}))
