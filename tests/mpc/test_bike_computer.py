"""Baselines ride on a bike computer's information; the head-unit open-loop baseline."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.mpc import SCENARIOS, MpcConfig, MpcStrategy
from ebike_ocp.mpc.bike_computer import BikeComputer
from ebike_ocp.params import Params, scaled_rider
from ebike_ocp.routes import Route
from ebike_ocp.sim import AggressiveStrategy, FollowerConfig, SimSettings, simulate
from ebike_ocp.studies.closed_loop import ride


class Spy:
    """An aggressive rider that writes down what it was shown."""

    def __init__(self) -> None:
        self.inner = AggressiveStrategy()
        self.name, self.sees_route = "spy", False
        self.seen: list[tuple[float, float, float]] = []

    def reset(self, ctx) -> None:
        self.inner.reset(ctx)

    def control(self, obs):
        self.seen.append((obs.t_s, obs.sof, obs.headwind_mps))
        return self.inner.control(obs)


def _route() -> Route:
    x = np.linspace(0.0, 8000.0, 161)
    return Route.from_profile(x, 60.0 * np.sin(x / 1200.0) + 0.03 * x, name="rolling-8km")


def test_the_strategy_sees_the_estimate_not_the_truth() -> None:
    """The plant's rider is weaker than the nominal one and the wind blows; the wrapped
    strategy is shown the nominal model's SOF estimate and no wind."""
    plant = Params().replace(
        rider={"fatigue_k_per_s": Params().rider.fatigue_k_per_s * 1.3},
        environment={"wind_speed_mps": 4.0, "wind_from_deg": 0.0},
    )
    spy = Spy()
    res = simulate(_route(), plant, BikeComputer(spy, Params()), SimSettings(dt_s=1.0))
    assert res.finished
    t_seen, sof_seen, wind_seen = (np.array(c) for c in zip(*spy.seen, strict=True))
    assert np.all(wind_seen == 0.0)
    true_sof = np.interp(t_seen, res.plan.column("time_s"), res.plan.column("sof"))
    assert np.max(true_sof) > 0.2
    # the nominal model is not this rider: what the strategy is shown is the estimate
    assert np.mean(np.abs(sof_seen - true_sof)) > 0.02


def test_with_the_true_rider_the_estimate_follows_the_truth() -> None:
    spy = Spy()
    res = simulate(_route(), Params(), BikeComputer(spy, Params()), SimSettings(dt_s=1.0))
    t_seen, sof_seen, _ = (np.array(c) for c in zip(*spy.seen, strict=True))
    true_sof = np.interp(t_seen, res.plan.column("time_s"), res.plan.column("sof"))
    assert np.max(np.abs(sof_seen - true_sof)) < 0.02


def test_head_unit_baseline_follows_power_targets_without_replanning() -> None:
    route, p = _route(), Params()
    cfg = MpcConfig(dx_m=250.0, replan=False, follower=FollowerConfig(tau_s=0.0))
    mpc = MpcStrategy(route, p, cfg, name="open-loop")
    weak = p.replace(rider={"mvc_n": scaled_rider(p.rider, [1.0, 1.0, 0.9]).mvc_n})
    r = ride(route, weak, SCENARIOS["none"], mpc, SimSettings(dt_s=1.0))
    assert r.finished and not mpc.records  # never re-planned
    assert r.plan.column("soc").min() >= 0.0


def test_the_strategy_is_shown_every_field_of_the_observation_as_it_was() -> None:
    """The wrapper builds the strategy's view field by field: all but SOF, F_max and the
    wind are the simulator's (a field added to Observation must be added there too)."""
    import dataclasses

    from ebike_ocp.sim.strategy import Observation

    class Keep(Spy):
        def control(self, obs):
            self.shown = obs
            return self.inner.control(obs)

    spy = Keep()
    bc = BikeComputer(spy, Params())
    simulate(_route(), Params(), bc, SimSettings(dt_s=1.0, max_time_s=1.0))
    obs = Observation(1.0, 2.0, 3.0, 0.4, 0.5, 0.06, 7.0, 8.0, 9.0, 10.0, None, 61.5)
    bc.control(obs)
    expect = dataclasses.replace(obs, sof=spy.shown.sof, f_max_n=spy.shown.f_max_n,
                                 headwind_mps=0.0)
    assert spy.shown == expect and spy.shown.f_max_n != obs.f_max_n


def test_one_candidate_is_stepped_on_floats_as_the_model_steps_it() -> None:
    """The paper's estimator (one candidate) integrates the rider model exactly as the
    simulator does, and its F_max follows its state (the memo is not stale)."""
    from ebike_ocp.model import rider_model
    from ebike_ocp.mpc.estimator import SofEstimator

    p = Params()
    est = SofEstimator(p.rider, factor_levels=None)
    m = rider_model(p)
    omega, sof, t = 8.0, 0.0, 0.0
    est.advance(t)
    for k in range(200):
        f = 400.0 if k < 150 else 50.0
        est.measure(f, f, omega)
        f_before = est.f_max_n(omega)
        assert f_before == est.f_max_n(omega)  # (the memo: the same state)
        sof = min(max(float(m.sof_step_force(sof, f, omega, 0.5, t)), 0.0), 1.5)
        t += 0.5
        assert est.advance(t) == sof
        assert est.f_max_n(omega) == float(m.max_pedal_force_n(sof, omega, t))
        assert est.f_max_n(omega) != f_before  # the state moved: F_max is recomputed
    assert est.sofs.shape == (1,) and est.best_index == 0


def test_one_candidate_corrected_at_a_clip_keeps_its_shape() -> None:
    from ebike_ocp.mpc.estimator import SofEstimator

    p = Params()
    est = SofEstimator(p.rider, factor_levels=None)
    omega, t = 8.0, 0.0
    for _ in range(100):  # far below the limit: the execution is learned (exact here)
        est.advance(t)
        est.measure(100.0, 100.0, omega)
        t += 0.5
    est.advance(t)
    f_max = est.f_max_n(omega)
    est.measure(0.8 * f_max, f_max, omega)  # asked for his limit, delivered far less: a clip
    assert est.corrections == 1 and est.sofs.shape == (1,)
    assert est.f_max_n(omega) == pytest.approx(0.8 * f_max, rel=1e-6)  # F_max is what he gave
