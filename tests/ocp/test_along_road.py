"""Plans audited along the road: the speed bound between the rows, the reported time against
the ride, no motor against the brake, the secondary criterion's cost (docs/model.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.checks.reintegration import (
    ALONG_ROAD_TOL,
    along_road_check,
    along_road_report,
    integrate_plan,
)
from ebike_ocp.mesh import Road
from ebike_ocp.model import rider_model, smooth_cadence_radps
from ebike_ocp.model.integrate import rk4_distance_step
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp.refine import refine_nodes, ride_intervals
from ebike_ocp.params import Params
from ebike_ocp.routes import Route, load_route

#: A 25 km/h cap and a 250 W motor (the EU pedelec's limits), by parameter overrides.
#: The climb at dx 125 m with the secondary criterion's cost measured (a second solve).
WITH_COST = OcpSettings(dx_m=125.0, measure_secondary_cost=True)
EU_BIKE = {"limits": {"v_max_mps": 25.0 / 3.6}, "motor": {"p_motoring_max_w": 250.0}}


def _flat_route() -> Route:
    """10 km of nearly flat road with gentle bumps (+-3 m)."""
    x = np.linspace(0.0, 10_000.0, 1001)
    return Route.from_profile(x, 50.0 + 3.0 * np.sin(x / 400.0), name="flat-10km")


@pytest.fixture(scope="module")
def climb_plan(climb_result):
    return climb_result.plan  # tests/ocp/conftest.py: the climb at dx 125 m, refined


@pytest.fixture(scope="module")
def eu_climb_plan(climb_route: Route):
    """The 25 km/h, 250 W bike on the climb at dx 125 m (one solve for two tests)."""
    return solve_route(climb_route, Params().replace(**EU_BIKE), WITH_COST).plan


def _assist_while_braking(plan) -> int:
    pem, fb = plan.column("p_em_w")[:-1], plan.column("brake_n")[:-1]
    return int(np.sum((pem > 5.0) & (fb > 5.0)))


def test_plan_holds_every_bound_along_the_road(climb_plan, climb_route, paper_params) -> None:
    """Held controls ridden on the route at 10 m: v <= v_max within 0.5 % at every step, and
    the plan's time is the ride's within 0.1 %."""
    chk = along_road_check(climb_plan, paper_params, climb_route)
    assert not any(along_road_report(chk, paper_params).values())
    assert chk.max_v_mps <= paper_params.limits.v_max_mps * (1.0 + ALONG_ROAD_TOL)
    assert chk.travel_time_rel_error < 1e-3
    assert chk.substeps >= 1 and chk.min_soc >= -1e-3


def test_the_audit_catches_an_overspeed_between_rows(climb_route, paper_params) -> None:
    """The uniform 125 m mesh (no refinement): every row at or below v_max, but inside the
    intervals the held controls ride well over it; the audit must say so."""
    res = solve_route(climb_route, paper_params, OcpSettings(dx_m=125.0, refine_rounds=0,
                                                                  measure_secondary_cost=False))
    assert res.plan.column("v_mps").max() <= paper_params.limits.v_max_mps + 1e-6
    chk = along_road_check(res.plan, paper_params, climb_route)
    report = along_road_report(chk, paper_params)
    assert report["speed <= v_max (m/s)"] > 0.5  # m/s over, between rows at the cap
    rides = ride_intervals(res.plan, paper_params, Road.from_route(climb_route, paper_params))
    assert np.sum(rides.max_v_mps > paper_params.limits.v_max_mps * 1.01) > 10


def test_the_audit_catches_bounds_it_is_told(climb_plan, climb_route) -> None:
    """The same plan judged with a lower v_max and a smaller battery fails both checks."""
    strict = Params().replace(limits={"v_max_mps": 13.0})
    chk = along_road_check(climb_plan, strict, climb_route)
    assert along_road_report(chk, strict)["speed <= v_max (m/s)"] > 0.9
    bad = type(chk)(**{**chk.__dict__, "min_soc": -0.02, "max_force_excess_n": 30.0})
    report = along_road_report(bad, strict)
    assert report["0 <= SOC <= 1"] == pytest.approx(0.02)
    assert report["F_rider <= F_max (N)"] == 30.0


def test_a_stalling_interval_is_an_infinite_defect(climb_plan, climb_route, paper_params) -> None:
    table = climb_plan.table.copy()
    table.loc[5, "brake_n"] = 2000.0  # stops the bicycle inside the interval
    from ebike_ocp.plan.plan import Plan

    rides = ride_intervals(Plan(table, climb_plan.summary), paper_params,
                           Road.from_route(climb_route, paper_params))
    assert np.isinf(rides.end_v_mps[5]) and np.all(np.isfinite(rides.end_v_mps[6:]))


def test_the_restarted_audit_rides_each_interval_from_the_plan(climb_plan, climb_route,
                                                               paper_params) -> None:
    """``restart``: every interval from the plan's state at its start. On a refined plan its
    end speeds are the plan's within a few cm/s, its time the plan's within 0.1 %; a row
    whose speed is forged 1 m/s off is caught at that row (and ridden from there, so the next
    interval is not: open loop it would carry on)."""
    p = paper_params
    chk = along_road_check(climb_plan, p, climb_route, restart=True)
    # the refinement holds the intervals it may cut within 0.014 m/s; those it may not (under
    # 4 m inside a road cell) keep their defect: 0.031 m/s measured on the climb
    assert chk.max_abs_v_error_mps <= 0.05
    assert chk.travel_time_rel_error < 1e-3
    assert not any(along_road_report(chk, p).values())
    from ebike_ocp.plan.plan import Plan

    table = climb_plan.table.copy()
    i = int(np.argmin(np.abs(table["v_mps"].to_numpy() - 8.0)))  # a row well below v_max
    table.loc[i, "v_mps"] += 1.0
    forged = Plan(table, climb_plan.summary)
    assert along_road_check(forged, p, climb_route, restart=True).max_abs_v_error_mps > 0.9


def test_refinement_cuts_on_road_edges() -> None:
    nodes = np.array([0.0, 125.0, 250.0])
    edges = np.arange(0.0, 251.0, 10.0) + 3.0  # road cells offset from the mesh
    new = refine_nodes(nodes, np.array([True, False]), 4, edges)
    assert set(new[1:4]) <= set(edges) and len(new) == 6  # three cuts, all on road edges
    inside = refine_nodes(np.array([0.0, 30.0]), np.array([True]), 4, np.array([13.0, 23.0]))
    np.testing.assert_array_equal(inside, [0.0, 13.0, 23.0, 30.0])  # every edge inside
    within = refine_nodes(np.array([0.0, 8.0]), np.array([True]), 4, np.array([-5.0, 20.0]))
    np.testing.assert_allclose(within, [0.0, 2.0, 4.0, 6.0, 8.0])  # one cell: equal parts


# The 25 km/h, 250 W bike's climb plan takes about 13 s: slow (the flat's and the paper bike's
# climb stay in the default run)
@pytest.mark.parametrize(("where", "bike"), [
    ("climb", "paper"), ("flat", "paper"), ("flat", "25 km/h 250 W"),
    pytest.param("climb", "25 km/h 250 W", marks=pytest.mark.slow)])
def test_no_motor_against_the_brake(bike: str, where: str,
                                    request: pytest.FixtureRequest) -> None:
    """No interval assists above 5 W while braking above 5 N; the secondary criterion
    (least battery energy, then rider work) costs at most 0.1 % of the travel time and
    brakes away no more than the time-only plan; assist/regeneration sign changes are
    reported and bounded."""
    if where == "climb":  # the climb's plans at dx 125 m, shared with the tests beside them
        plan = request.getfixturevalue("climb_plan" if bike == "paper" else "eu_climb_plan")
    else:
        p = Params() if bike == "paper" else Params().replace(**EU_BIKE)
        plan = solve_route(_flat_route(), p, WITH_COST).plan
    s = plan.summary
    assert _assist_while_braking(plan) == 0 == s["assist_while_braking_intervals"]
    sec = s["secondary_criterion"]
    assert 0.0 <= sec["time_cost_rel"] <= 1e-3 or abs(sec["time_cost_rel"]) <= 1e-5
    assert s["brake_energy_wh"] <= sec["time_alone_brake_energy_wh"] + 0.1
    assert s["battery_energy_wh"] <= sec["time_alone_battery_energy_wh"] + 0.1
    # the climb's changes follow its terrain (at v_max the motor holds the speed: assist
    # above about -1.5 % grade, regeneration below); the flat calls for none at all
    assert s["assist_sign_changes_per_10km"] <= (30.0 if where == "climb" else 2.0)


@pytest.mark.slow  # the 25 km/h, 250 W bike's climb plan (above)
def test_time_only_plans_did_fight_the_brake(eu_climb_plan) -> None:
    """What the secondary criterion removes: on the climb with the 25 km/h, 250 W bike the
    plan of the travel time alone assists while braking and brakes far more."""
    plan = eu_climb_plan
    sec = plan.summary["secondary_criterion"]
    assert sec["time_alone_assist_while_braking_intervals"] > 10
    assert sec["time_alone_brake_energy_wh"] > 5 * plan.summary["brake_energy_wh"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mt-tam-century", "c1_tunitas_pagemill_2013.gpx"])
def test_long_routes_hold_the_speed_bound_along_the_road(name: str) -> None:
    shared = Path(__file__).resolve().parents[2].parent / "shared" / "routes"
    path = name if name == "mt-tam-century" else shared / name
    if name != "mt-tam-century" and not (shared / name).is_file():
        pytest.skip(f"{path} not found")
    route, p = load_route(path), Params()
    plan = solve_route(route, p, WITH_COST).plan
    chk = along_road_check(plan, p, route)
    assert chk.max_v_mps <= p.limits.v_max_mps * 1.005
    assert chk.travel_time_rel_error <= 1e-3
    assert plan.summary["assist_while_braking_intervals"] == 0
    assert plan.summary["secondary_criterion"]["time_cost_rel"] <= 1e-3


@pytest.mark.slow  # a Python RK4 reference at 0.5 m over the climb: about 10 s
def test_the_audits_rides_match_a_fine_reference(climb_plan, climb_route, paper_params) -> None:
    """Each interval ridden from the plan's state under its controls: the audit (steps of
    at most ``AUDIT_STEP_M``, cut at the road's edges) against the same ride in 0.05 m
    steps. With steps that straddled grade changes the audit was off by 0.03 m/s on the
    century, twice the 0.014 m/s it judges end speeds by (measured 2026-12-24)."""
    p = paper_params
    road = Road.from_route(climb_route, p)
    rides = ride_intervals(climb_plan, p, road)
    t = climb_plan.table
    x = t["distance_m"].to_numpy(float)
    ctrl = [t[c].to_numpy(float)[:-1] for c in ("p_rider_w", "p_em_w", "brake_n")]
    y = np.vstack([np.zeros(len(x) - 1)] + [t[c].to_numpy(float)[:-1]
                                            for c in ("v_mps", "sof", "soc")])
    k = int(np.ceil(np.max(np.diff(x)) / 0.05))
    h = np.diff(x) / k
    rider = rider_model(p)
    for s in range(k):
        grade, wind = road.at(x[:-1] + (s + 0.5) * h)
        y = rk4_distance_step(y, h, *ctrl, grade, wind, smooth_cadence_radps, p, rider)
    assert np.max(np.abs(rides.end_v_mps - y[1])) < 5e-3
    assert np.max(np.abs(rides.time_s - y[0])) < 5e-3


@pytest.mark.slow  # the checker's rides at 1 m over the climb: about 7 s
def test_the_checkers_ride_cuts_its_steps_at_the_roads_edges(climb_plan, climb_route,
                                                            paper_params) -> None:
    """The independent re-integration on a road whose 7 m cells fall between the plan's
    nodes: its 2 m steps, cut at every edge, ride as 0.5 m steps do. (Uniform 2 m steps
    sampling the road at their midpoints rode part of each step across an edge on the wrong
    grade: the top speed 0.018 m/s low on the climb's 125 m plan, measured 2026-12-24.)"""
    road = Road.from_route(climb_route, paper_params, 7.0)
    coarse, fine = (integrate_plan(climb_plan, paper_params, road=road, step_m=h, restart=True)
                    for h in (2.0, 0.5))
    assert abs(coarse.max_v_mps - fine.max_v_mps) < 1e-4
    assert abs(coarse.max_abs_v_error_mps - fine.max_abs_v_error_mps) < 1e-4
    assert abs(coarse.travel_time_s - fine.travel_time_s) < 1e-3
