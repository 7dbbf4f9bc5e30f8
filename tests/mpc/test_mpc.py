"""MPC: warm-start re-use, the fallback path, the SOF estimator, scenarios and a short ride."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebike_ocp.errors import InputError
from ebike_ocp.model import pedal_force_n
from ebike_ocp.mpc import (
    SCENARIOS,
    MpcConfig,
    MpcStrategy,
    PlantRider,
    Scenario,
    SofEstimator,
    load_scenario,
    scenario_from_dict,
)
from ebike_ocp.mpc.estimator import DEFAULT_FACTOR_LEVELS
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp.receding import ShrinkingHorizonPlanner
from ebike_ocp.params import RIDER_FATIGUE_FIELDS, Params, scaled_rider
from ebike_ocp.routes import Route, load_route
from ebike_ocp.sim import AggressiveStrategy, SimSettings, simulate
from ebike_ocp.studies.closed_loop import ride, run_mpc


@pytest.fixture(scope="module")
def climb() -> Route:
    return load_route("mt-tam-climb")


@pytest.fixture(scope="module")
def short_route() -> Route:
    x = np.linspace(0.0, 6000.0, 121)
    z = 40.0 * np.sin(x / 900.0) + 0.02 * x
    return Route.from_profile(x, z, name="synthetic-6km")


@pytest.fixture(scope="module")
def params() -> Params:
    return Params()


# A wall-clock budget that never binds: what these tests assert must not depend on how fast
# (or how loaded) the machine is. The budgets themselves are measured by benchmarks/.
NO_WALL_LIMIT_S = 3600.0


# --- warm starts and the shrinking NLPs ------------------------------------------------------
def test_unchanged_replan_reuses_warm_start(climb: Route, params: Params) -> None:
    planner = ShrinkingHorizonPlanner(climb, params, OcpSettings(dx_m=250.0),
                                      max_wall_time_s=NO_WALL_LIMIT_S)
    first = planner.initial_plan()
    assert first.plan.converged
    cold_iters = first.plan.summary["iterations"]
    node = 20
    state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[node]
    rp = planner.replan(node, state)
    assert rp.converged
    # the warm start is used: fewer iterations than the cold solve (no platform's count)
    assert rp.iterations < cold_iters
    assert rp.plan.travel_time_s == pytest.approx(first.plan.travel_time_s, rel=1e-4)
    # the second solve of the same problem again, from the first re-plan: the same plan
    rp2 = planner.replan(node, state)
    assert rp2.converged
    assert rp2.iterations <= rp.iterations
    assert rp2.plan.travel_time_s == pytest.approx(rp.plan.travel_time_s, rel=1e-6)


def test_shrinking_ladder_solves_smaller_tails(climb: Route, params: Params) -> None:
    planner = ShrinkingHorizonPlanner(climb, params, OcpSettings(dx_m=250.0),
                                      max_wall_time_s=NO_WALL_LIMIT_S, shrink_ratio=0.7)
    full = ShrinkingHorizonPlanner(climb, params, OcpSettings(dx_m=250.0),
                                   max_wall_time_s=NO_WALL_LIMIT_S)
    first = planner.initial_plan()
    full.initial_plan()
    n = planner.mesh.n_intervals
    node = int(0.6 * n)
    state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[node] * [0.9, 1.0, 0.97]
    a, b = planner.replan(node, state), full.replan(node, state)
    assert a.converged and b.converged
    assert a.n_intervals_solved < n
    assert a.n_intervals_solved >= n - node
    # the same problem, solved on a smaller NLP: the same plan
    assert a.plan.travel_time_s == pytest.approx(b.plan.travel_time_s, rel=1e-4)
    np.testing.assert_allclose(a.plan.column("soc")[node:], b.plan.column("soc")[node:],
                               atol=2e-3)
    assert a.plan.column("v_mps")[node] == pytest.approx(state[0], rel=1e-6)


def test_replan_from_a_tails_first_node_holds_the_measured_state(climb: Route,
                                                                   params: Params) -> None:
    """A re-plan from the first node of a tail NLP fixes the measurement in the tail's start
    state, which the whole route holds as the end of the interval before: the plan shows the
    measurement there (it showed the old plan's state, speed and SOC alike)."""
    planner = ShrinkingHorizonPlanner(climb, params, OcpSettings(dx_m=250.0),
                                      max_wall_time_s=NO_WALL_LIMIT_S, shrink_ratio=0.8)
    first = planner.initial_plan()
    node = planner.tails[2].offset
    assert planner.tail_for(node) is planner.tails[2]
    state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[node] * [0.9, 1.0, 0.97]
    rp = planner.replan(node, state)
    assert rp.converged
    np.testing.assert_allclose(rp.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[node],
                               state, rtol=1e-9)


def test_soc_reserve_is_kept(climb: Route, params: Params) -> None:
    planner = ShrinkingHorizonPlanner(climb, params, OcpSettings(dx_m=250.0), soc_min=0.3,
                                      max_wall_time_s=NO_WALL_LIMIT_S)
    first = planner.initial_plan()
    assert first.plan.converged
    assert first.plan.column("soc").min() >= 0.3 - 1e-6


# --- fallback ----------------------------------------------------------------------------------
def test_failed_replan_falls_back_to_last_good_plan(short_route: Route, params: Params,
                                                    caplog: pytest.LogCaptureFixture) -> None:
    cfg = MpcConfig(dx_m=250.0, replan_every_m=1000.0, max_iter=1)
    mpc = MpcStrategy(short_route, params, cfg)
    first = mpc.first_plan
    with caplog.at_level("WARNING", logger="ebike_ocp.mpc"):
        r = ride(short_route, params, SCENARIOS["power-bias"], mpc, SimSettings(dt_s=1.0))
    assert r.finished
    assert mpc.records, "the ride should have tried to re-plan"
    assert all(rec.fallback and not rec.converged for rec in mpc.records)
    assert mpc.plan is first  # never replaced
    assert len(mpc.messages) == len(mpc.records)
    assert "keeping the last good plan" in caplog.text


def test_solver_exception_is_a_fallback(short_route: Route, params: Params) -> None:
    mpc = MpcStrategy(short_route, params, MpcConfig(dx_m=250.0))

    def boom(node: int, state: np.ndarray, *args: object, **kwargs: object) -> None:
        raise RuntimeError("solver crashed")

    # (the ignore below: the test replaces the method with one that fails)
    mpc.planner.replan = boom  # type: ignore[method-assign]
    r = ride(short_route, params, SCENARIOS["none"], mpc, SimSettings(dt_s=1.0))
    assert r.finished
    assert mpc.records and all(rec.fallback for rec in mpc.records)
    assert "solver crashed" in mpc.messages[0]


# --- SOF estimator -------------------------------------------------------------------------------
@pytest.mark.parametrize("bank", [False, True], ids=["nominal-only", "bank"])
def test_sof_estimator_matches_simulator_with_nominal_rider(climb: Route, params: Params,
                                                            bank: bool) -> None:
    """The estimator, fed the power meter, reproduces the simulator's true SOF; with the bank
    of candidate riders the most probable one stays the nominal rider (the aggressive
    strategy over-asks him thousands of times: every clip is his true limit)."""

    class Probe(AggressiveStrategy):
        def reset(self, ctx):
            super().reset(ctx)
            self.est = SofEstimator(params.rider, sof0=params.initial.sof,
                                    factor_levels=DEFAULT_FACTOR_LEVELS if bank else None)
            self.pairs: list[tuple[float, float]] = []

        def measure(self, f_delivered_n: float, f_requested_n: float, cadence: float) -> None:
            f_pow = pedal_force_n(params.rider.p_max_w, cadence, params) if cadence > 0 else 1e9
            self.est.measure(f_delivered_n, f_requested_n, cadence, float(f_pow))

        def control(self, obs):
            self.pairs.append((obs.sof, self.est.advance(obs.t_s)))
            return super().control(obs)

    probe = Probe()
    plant = PlantRider(probe)
    simulate(climb, params, plant, SimSettings(dt_s=1.0))
    true, est = np.array(probe.pairs).T
    assert true.max() > 0.3  # the ride does fatigue the rider
    assert plant.overask_steps > 100  # and clips him at his limit
    assert np.max(np.abs(true - est)) < 1e-9
    np.testing.assert_array_equal(probe.est.factor_estimate, [1.0, 1.0, 1.0])


def _ride_at_the_limit(est: SofEstimator, true_rider, *, execution=None, steps: int = 1500,
                       omega: float = 9.0, dt: float = 0.5) -> list[float]:
    """Ask the rider for his estimated limit (as the MPC's force cap does: 0.99, or 0.97
    after a clip) after two minutes of easy riding; the relative over-asks, step by step."""
    from ebike_ocp.model import dsof_dt_per_s, dynamic_force_limit_n

    execution = execution or (lambda: 1.0)
    sof = 0.0
    over = []
    for i in range(steps):
        t = i * dt
        est.advance(t)
        f_true = float(dynamic_force_limit_n(sof, omega, true_rider))
        margin = 0.97 if est.recently_clipped(t) else 0.99
        f_req = 150.0 if t < 120.0 else margin * est.f_max_n(omega)
        f_del = min(f_req * execution(), f_true)
        est.measure(f_del, f_req, omega)
        over.append(f_req / f_true - 1.0)
        mid = sof + 0.5 * dt * float(dsof_dt_per_s(sof, f_del, true_rider))
        sof += dt * float(dsof_dt_per_s(mid, f_del, true_rider))
    return over


def test_estimator_identifies_a_weaker_rider_and_stops_over_asking(params: Params) -> None:
    """A rider with k +20 %, R -20 %, MVC -20 % (between the bank's grid points): the first
    clips reveal him, after which he is no longer asked for more than he has."""
    weak = scaled_rider(params.rider, [1.2, 0.8, 0.8])
    est = SofEstimator(params.rider)
    over = np.array(_ride_at_the_limit(est, weak))
    assert est.corrections > 0
    assert max(over) > 0.2  # at first the nominal model over-asks him, by a lot
    # the first clip gives him away: from then on he is over-asked only by the clip
    # detector's resolution (a few 0.01 %, on under 3 % of the steps)
    assert np.sum(over > 0.001) <= 2
    assert np.mean(over > 0.0) < 0.03
    assert est.factor_estimate[2] < 0.9  # a weak MVC found


def test_estimator_keeps_a_nominal_rider_nominal(params: Params) -> None:
    est = SofEstimator(params.rider)
    over = _ride_at_the_limit(est, params.rider)
    assert max(over) <= 0.0 and est.corrections == 0
    np.testing.assert_array_equal(est.factor_estimate, [1.0, 1.0, 1.0])


def test_estimator_does_not_take_a_noisy_biased_rider_for_a_weak_one(params: Params) -> None:
    """A nominal rider who delivers 8 % less than asked with 5 % noise: short deliveries are
    his execution, not his limit."""
    rng = np.random.default_rng(1)
    est = SofEstimator(params.rider)
    _ride_at_the_limit(est, params.rider, execution=lambda: 0.92 + 0.05 * rng.standard_normal())
    assert est.exec_mean == pytest.approx(0.92, abs=0.02)
    assert est.factor_estimate[2] >= 0.925  # never taken for the weak-MVC riders
    assert est.corrections <= 2


def test_replan_for_an_identified_rider_is_the_plan_made_for_him(climb: Route,
                                                                  params: Params) -> None:
    """k, R, MVC are NLP parameters of the re-planner: re-planning the whole route for a
    weaker rider gives the plan of an NLP built with his values."""
    weak = scaled_rider(params.rider, [1.2, 0.8, 0.8])
    settings = OcpSettings(dx_m=250.0)
    planner = ShrinkingHorizonPlanner(climb, params, settings, max_wall_time_s=NO_WALL_LIMIT_S,
                                      max_iter=500)
    first = planner.initial_plan()
    x0 = np.array([params.initial.v_mps, params.initial.sof, params.initial.soc])
    rp = planner.replan(0, x0, rider=weak)
    weak_params = params.replace(rider={f: getattr(weak, f) for f in RIDER_FATIGUE_FIELDS})
    # the re-planner's mesh stays uniform; the reference solve on that same mesh
    ref = solve_route(climb, weak_params, OcpSettings(dx_m=250.0, refine_rounds=0,
                                                      first_mesh="uniform"))
    assert rp.converged and ref.plan.converged
    assert rp.plan.travel_time_s == pytest.approx(ref.plan.travel_time_s, rel=1e-4)
    assert rp.plan.travel_time_s > 1.02 * first.plan.travel_time_s
    # the plan's force limit column is the weak rider's
    assert np.all(rp.plan.column("f_rider_n")[:-1] <= rp.plan.column("f_max_n")[:-1] + 1.0)


def test_mpc_never_reads_the_true_sof(short_route: Route, params: Params) -> None:
    mpc = MpcStrategy(short_route, params, MpcConfig(dx_m=250.0))
    r = ride(short_route, params, SCENARIOS["none"], mpc, SimSettings(dt_s=1.0))
    assert r.finished  # PlantRider hid obs.sof (NaN): a read would have poisoned the ride
    assert all(math.isfinite(s) for s in mpc.trace_sof)


# --- scenarios ----------------------------------------------------------------------------------
def test_named_scenarios_build_plants(params: Params) -> None:
    for name, sc in SCENARIOS.items():
        assert load_scenario(name) is sc
        plant = sc.plant_params(params)
        assert plant.rider.mvc_n == pytest.approx(params.rider.mvc_n * sc.mvc_factor)
    assert SCENARIOS["battery-aged"].plant_params(params).battery.capacity_ah == pytest.approx(
        0.8 * params.battery.capacity_ah)
    assert SCENARIOS["none"].is_nominal and SCENARIOS["none"].headwind_fn() is None


def test_gusts_are_seeded_and_reproducible() -> None:
    sc = SCENARIOS["gusty"]
    a, b = sc.headwind_fn(3600.0), sc.headwind_fn(3600.0)
    assert a is not None and b is not None
    ts = np.arange(0.0, 3600.0, 7.0)
    va = np.array([a(t, 0.0) for t in ts])
    assert np.array_equal(va, [b(t, 0.0) for t in ts])
    assert va.std() > 0.5 and abs(va.mean() - sc.headwind_mps) < 1.5
    other = Scenario(name="g2", seed=99, headwind_mps=2.0, gust_std_mps=2.0).headwind_fn(3600.0)
    assert other is not None and not np.array_equal(va, [other(t, 0.0) for t in ts])


def test_scenario_toml_round_trip(tmp_path) -> None:
    f = tmp_path / "weak-wind.toml"
    f.write_text('seed = 3\n[rider]\nmvc_factor = 0.8\n[wind]\nheadwind_mps = 2.5\n'
                 'gust_std_mps = 1.0\n[battery]\ncapacity_factor = 0.9\n')
    sc = load_scenario(f)
    assert sc.name == "weak-wind" and sc.seed == 3
    assert (sc.mvc_factor, sc.headwind_mps, sc.gust_std_mps, sc.capacity_factor) == (
        0.8, 2.5, 1.0, 0.9)


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"rider": {"mvc_factor": 2.0}}, "rider.mvc_factor"),
        ({"rider": {"fatigue_k_factor": "high"}}, "rider.fatigue_k_factor"),
        ({"rider": {"stamina": 1.0}}, "rider.stamina"),
        ({"execution": {"power_noise": -0.1}}, "execution.power_noise"),
        ({"wind": {"headwind_mps": float("nan")}}, "wind.headwind_mps"),
        ({"wind": {"gust_time_s": 0.0}}, "wind.gust_time_s"),
        ({"battery": {"capacity_factor": 0.0}}, "battery.capacity_factor"),
        ({"battery": 0.8}, "[battery]"),
        ({"seed": -1}, "seed"),
        ({"weather": {}}, "weather"),
    ],
)
def test_scenario_validation_names_the_field(data: dict, field: str) -> None:
    with pytest.raises(InputError, match=field.replace("[", r"\[").replace("]", r"\]")):
        scenario_from_dict(data, origin="test.toml")


def test_bad_scenario_file_and_name(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[rider\nmvc_factor = 1")
    with pytest.raises(InputError, match=r"scenario file .* is not valid TOML"):
        load_scenario(bad)
    with pytest.raises(InputError, match="unknown scenario"):
        load_scenario("no-such-scenario")


# --- a short closed loop --------------------------------------------------------------------------
def test_closed_loop_on_climb_under_headwind(climb: Route, params: Params) -> None:
    # no wall-clock budget: "no fallbacks" must hold on a slow or loaded machine too
    cfg = MpcConfig(dx_m=250.0, replan_every_m=1000.0, max_wall_time_s=NO_WALL_LIMIT_S)
    run = run_mpc(climb, params, SCENARIOS["headwind"], cfg, SimSettings(dt_s=1.0))
    s = run.summary
    assert s["status"] == "finished"
    assert s["replans"] >= 15 and s["fallbacks"] == 0
    assert s["breaches"]["rider_overask_steps"] == 0
    assert s["breaches"]["battery_empty_time_s"] == 0.0
    json.dumps(s)  # JSON-ready
    t = run.trace.table
    for col in ("planned_v_mps", "planned_soc", "first_plan_time_s", "sof_estimate"):
        assert col in t.columns and np.isfinite(t[col]).all()
    # the headwind slows the plant: the ride is slower than the nominal first plan
    assert s["travel_time_s"] > s["first_plan_time_s"]


@settings(max_examples=15, deadline=None)
@given(
    factors=st.tuples(*[st.floats(0.75, 1.25)] * 3),
    bias=st.floats(-0.1, 0.1),
    noise=st.sampled_from([0.0, 0.01, 0.02, 0.05]),
    omega=st.floats(6.0, 12.0),
    seed=st.integers(0, 2**16),
)
def test_estimator_property_riders_of_any_strength(factors, bias, noise, omega, seed) -> None:
    """Any rider within +-25 %, any execution bias and noise: the estimates stay finite and in
    range, the posterior is a distribution, and once a clip has shown the rider's limit the
    cap does not stay above it (no more than a handful of notable over-asks)."""
    p = Params()
    true = scaled_rider(p.rider, list(factors))
    rng = np.random.default_rng(seed)
    est = SofEstimator(p.rider)
    over = np.array(_ride_at_the_limit(
        est, true, steps=700, omega=omega,
        execution=lambda: 1.0 + bias + noise * rng.standard_normal()))
    assert np.all(np.isfinite(est.sofs)) and 0.0 <= est.sof <= 1.5
    w = est.posterior()
    assert np.all(w >= 0.0) and w.sum() == pytest.approx(1.0)
    assert math.isfinite(est.f_max_n(omega)) and est.f_max_n(omega) > 0.0
    if noise <= 0.02 and abs(bias) <= 0.03:
        # over-asks by more than 5 % are the reveal of a weaker rider (a noisy one takes a
        # few steps to show it), not a habit. (A rider who habitually delivers less than asked
        # by about as much as he is over-asked rarely reaches his limit, so it hardly shows;
        # with 5 % noise a weak rider's clips hide in the noise for a minute or so: both
        # documented in docs/mpc.md.)
        assert np.sum(over > 0.05) <= 10


# --- wind estimate -------------------------------------------------------------------------------
def test_headwind_estimator_finds_a_constant_headwind(climb: Route, params: Params) -> None:
    """The power balance over each step gives the wind the route's model does not know: a
    3 m/s headwind is found to within 0.1 m/s, and no wind is found where there is none."""
    for wind in (3.0, 0.0):
        sc = Scenario(name="w", headwind_mps=wind)
        mpc = MpcStrategy(climb, params, MpcConfig(dx_m=250.0, estimate_wind=True))
        r = ride(climb, params, sc, mpc, SimSettings(dt_s=0.5))
        assert r.finished
        assert mpc.wind.samples > 1000
        assert mpc.wind.estimate_mps == pytest.approx(wind, abs=0.1)
