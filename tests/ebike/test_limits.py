"""The e-bike's limits (cut-off, assist ratio, pedal-required, no regeneration) hold in the
NLP, the DP and the simulator alike, on the first 5 km of the bundled climb (237 m to 457 m, with
fast stretches above the cut-off); the checker catches forged plans."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.checks.assist import assist_above_cutoff_rows, assist_report, max_violation_w
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.plan.plan import Plan
from ebike_ocp.sim import AggressiveStrategy, PlanFollower, simulate

EU = with_ebike(Params(), "eu-pedelec")
ECO = EU.replace(motor={"assist_mode": "eco"})
TOL_W = 1.0  # the must-show: at most 1 W of assistance where none is allowed


@pytest.fixture(scope="module")
def nlp_eu(short_climb):
    return solve_route(short_climb, EU, OcpSettings.accurate()).plan


@pytest.fixture(scope="module")
def nlp_eco(short_climb):
    return solve_route(short_climb, ECO, OcpSettings()).plan


@pytest.fixture(scope="module")
def dp_eu(short_climb):
    return solve_route_dp(short_climb, EU, DPSettings()).plan


@pytest.fixture(scope="module")
def dp_eco(short_climb):
    return solve_route_dp(short_climb, ECO, DPSettings()).plan


@pytest.fixture(scope="module")
def sim_eu(short_climb, nlp_eu):
    return simulate(short_climb, EU, PlanFollower(nlp_eu)).plan


@pytest.fixture(scope="module")
def sim_eco(short_climb, nlp_eco):
    return simulate(short_climb, ECO, PlanFollower(nlp_eco)).plan


PLANS = ["nlp_eu", "dp_eu", "sim_eu"]
MODE_PLANS = ["nlp_eco", "dp_eco", "sim_eco"]


@pytest.mark.parametrize("name", PLANS)
def test_no_assist_above_the_cutoff(name, request) -> None:
    plan: Plan = request.getfixturevalue(name)
    assert assist_above_cutoff_rows(plan, EU) > 10  # the rule is exercised: fast rows exist
    assert assist_report(plan, EU)["assist above the cut-off (W)"] <= TOL_W
    # ... but the motor does help below it (the limit is not 'no motor at all')
    assert plan.table["p_em_w"].max() > 100.0


@pytest.mark.parametrize("name", PLANS)
def test_motor_within_its_peak_and_no_regeneration(name, request) -> None:
    plan: Plan = request.getfixturevalue(name)
    r = assist_report(plan, EU)
    assert r["motor above its peak (W)"] <= 1e-6
    assert r["regeneration on a drive that cannot (W)"] <= 1e-6
    assert plan.table["p_em_w"].min() >= -1e-6


@pytest.mark.parametrize("name", PLANS)
def test_pedal_required_and_largest_ratio(name, request) -> None:
    plan: Plan = request.getfixturevalue(name)
    r = assist_report(plan, EU)
    assert r["assist without pedalling (W)"] <= TOL_W
    assert r["assist above the ratio (W)"] <= TOL_W


@pytest.mark.parametrize("name", MODE_PLANS)
def test_assist_mode_ratio_holds(name, request) -> None:
    plan: Plan = request.getfixturevalue(name)
    t = plan.table
    assert set(t["assist_mode"]) == {"eco"}
    eta = ECO.bike.drivetrain_efficiency
    excess = t["p_em_w"] - 0.6 * eta * t["p_rider_w"]
    assert excess.max() <= TOL_W
    assert max_violation_w(assist_report(plan, ECO)) <= TOL_W


def test_eco_mode_binds_and_costs_time(nlp_eu, nlp_eco) -> None:
    """The ratio is not vacuous: in eco the motor gives less and the ride is slower."""
    assert nlp_eco.travel_time_s > nlp_eu.travel_time_s * 1.005
    t = nlp_eco.table
    assist = t["p_em_w"] > 1.0
    ratio = t["p_em_w"][assist] / (0.95 * t["p_rider_w"][assist])
    assert ratio.max() == pytest.approx(0.6, rel=1e-3)


def test_dp_agrees_with_nlp(nlp_eu, dp_eu, nlp_eco, dp_eco) -> None:
    """On the first 5 km of the climb the DP's grid (0.44 m/s against a 2 km/h fade) and its
    in-segment speed limiter cost it up to 2 % (measured +1.1 % free split, +0.9 % eco; on the
    whole climb +1.7 % and +2.0 %); the century's agreement is the slow test's."""
    for nlp, dp in ((nlp_eu, dp_eu), (nlp_eco, dp_eco)):
        assert abs(dp.travel_time_s / nlp.travel_time_s - 1.0) < 0.03


def test_per_section_modes_are_ridden_in_the_simulator(short_climb, nlp_eu) -> None:
    """The free-split plan's section modes cover its assist; the follower sets them and the
    simulated drive holds each section's ratio."""
    t = nlp_eu.table
    assert "assist_mode" in t.columns and len(set(t["assist_mode"])) >= 2
    assert assist_report(nlp_eu, EU)["assist above the ratio (W)"] <= TOL_W
    sim = simulate(short_climb, EU, PlanFollower(nlp_eu)).plan
    x = t["distance_m"].to_numpy()
    idx = np.clip(np.searchsorted(x, sim.table["distance_m"].to_numpy(), side="right") - 1,
                  0, len(x) - 2)
    ratio = {"off": 0.0, **dict(zip(EU.motor.assist_mode_names, EU.motor.assist_mode_ratios,
                                    strict=True))}
    r = t["assist_mode"].map(ratio).to_numpy()[idx]
    assert (sim.table["p_em_w"] - r * 0.95 * sim.table["p_rider_w"]).max() <= TOL_W


@pytest.mark.parametrize("name", ["eu-pedelec", "us-class-1", "us-class-2", "us-class-3",
                                  "s-pedelec"])
def test_simulated_drive_clips_a_greedy_strategy(short_climb, name) -> None:
    """Full motor all the time: the simulated drive enforces every rule of the class."""
    p = with_ebike(Params(), name)
    plan = simulate(short_climb, p, AggressiveStrategy()).plan
    assert max_violation_w(assist_report(plan, p)) <= TOL_W


def test_regenerating_class_does_regenerate(short_climb) -> None:
    """Negative control for the no-regeneration checks: the s-pedelec's hub regenerates."""
    p = with_ebike(Params(), "s-pedelec")
    plan = solve_route(short_climb, p, OcpSettings()).plan
    assert plan.table["p_em_w"].min() < -10.0
    assert max_violation_w(assist_report(plan, p)) <= TOL_W


def test_throttle_class_assists_without_pedalling_below_cutoff(short_climb) -> None:
    p = with_ebike(Params(), "us-class-2")
    plan = solve_route(short_climb, p, OcpSettings()).plan
    assert max_violation_w(assist_report(plan, p)) <= TOL_W
    assert assist_report(plan, p)["assist above the cut-off (W)"] <= TOL_W


def test_cutoff_costs_time_against_the_same_drive_without_it(short_climb, nlp_eu) -> None:
    free = EU.replace(motor={"assist_cutoff_kmh": float("inf")})
    assert solve_route(short_climb, free, OcpSettings()).plan.travel_time_s < (
        nlp_eu.travel_time_s)


@pytest.mark.parametrize(
    ("column", "change", "rule"),
    [
        ("p_em_w", lambda t, fast: t.loc[fast, "p_em_w"].clip(lower=50.0),
         "assist above the cut-off (W)"),
        ("p_em_w", lambda t, fast: t["p_em_w"] * 0 + 700.0, "motor above its peak (W)"),
        ("p_em_w", lambda t, fast: t["p_em_w"].clip(upper=-5.0),
         "regeneration on a drive that cannot (W)"),
        ("p_rider_w", lambda t, fast: t["p_rider_w"] * 0.0, "assist without pedalling (W)"),
        ("p_rider_w", lambda t, fast: t["p_rider_w"] * 0.1, "assist above the ratio (W)"),
    ],
)
def test_checker_rejects_forged_plans(nlp_eu, column, change, rule) -> None:
    t = nlp_eu.table.copy()
    fast = t["v_mps"] > 25.0 / 3.6 * 1.01
    if rule == "assist above the cut-off (W)":
        t.loc[fast, column] = change(t, fast)
    else:
        t[column] = change(t, fast)
    t = t.drop(columns=["assist_mode"])  # judged against the bike's own ratio
    report = assist_report(Plan(table=t, summary=dict(nlp_eu.summary)), EU)
    assert report[rule] > TOL_W


def test_mpc_rides_the_pedelec_within_its_rules(short_climb) -> None:
    """The MPC's re-plans (the NLP) and its plant (the simulated drive) keep the class's rules."""
    from ebike_ocp.mpc import MpcConfig, load_scenario
    from ebike_ocp.studies.closed_loop import run_mpc

    run = run_mpc(short_climb, EU, load_scenario("none"), MpcConfig())
    plan = run.trace
    assert plan.summary["status"] == "finished"
    assert assist_above_cutoff_rows(plan, EU) > 10
    assert max_violation_w(assist_report(plan, EU)) <= TOL_W
    assert len(run.plans) > 3  # the re-plans, each a whole-route plan
    for _, replan in run.plans:
        assert max_violation_w(assist_report(replan, EU)) <= TOL_W
