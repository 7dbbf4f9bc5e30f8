"""Baselines ride on a bike computer's information; the head-unit open-loop baseline."""

from __future__ import annotations

import numpy as np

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
