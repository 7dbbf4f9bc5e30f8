"""The even assist's calibration: the search's pieces, and its contract on a small route and on
the climb (the smallest assist within ASSIST_TOL_W whose ride's lowest SOC is <= soc_tol: the
largest the battery sustains for the whole ride)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from tests.sim.conftest import hill_route

from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings, simulate
from ebike_ocp.sim.strategies import EvenPacingStrategy, calibrate_even_assist
from ebike_ocp.sim.strategies import even as ev

SOC_TOL = 0.005


def test_the_cost_of_assist_is_the_battery_models_and_its_inverse_inverts_it() -> None:
    u = ev._soc_cost(Params())
    assert u(0.0) == 0.0 and u(100.0) > 2.0 * u(50.0) > 0.0  # convex: the battery's losses
    for pa in (0.0, 12.5, 70.0, 333.0):
        assert ev._inverse(u, u(pa), 800.0) == pytest.approx(pa, abs=1e-9)
    assert ev._inverse(u, -1.0, 800.0) == 0.0 and ev._inverse(u, u(900.0), 800.0) == 800.0


def test_the_next_assist_lands_on_the_side_the_bracket_lacks() -> None:
    assert ev._next_assist(0.0, 800.0, 70.0) == pytest.approx(70.4)  # a ride with energy left
    assert ev._next_assist(0.0, 45.0, 41.0) == pytest.approx(40.6)  # a ride that emptied it
    # an aim outside the bracket (a bad prediction) bisects instead
    assert ev._next_assist(60.0, 61.0, 75.0) == pytest.approx(60.5)
    assert ev._next_assist(60.0, 61.0, 20.0) == pytest.approx(60.5)


def test_the_root_is_the_secant_across_it_or_newtons_step_far_from_it() -> None:
    u = ev._soc_cost(Params())
    lo, hi = ev._Ride(40.0, 0.02, 18000.0), ev._Ride(42.0, -0.02, 18000.0)
    assert ev._predict_root([lo, hi], u, 800.0) == pytest.approx(41.0, abs=0.05)
    # one side, far apart: the secant is not trusted, Newton's step from the nearest ride
    far, near = ev._Ride(0.0, 0.99, 17000.0), ev._Ride(45.0, 0.5, 18000.0)
    newton = ev._inverse(u, u(45.0) + 0.5 / 18000.0, 800.0)
    assert ev._predict_root([far, near], u, 800.0) == pytest.approx(newton)
    # nothing falls with the assist (no assisted time): the top of the range
    assert ev._predict_root([ev._Ride(0.0, 0.5, 0.0)], u, 800.0) == 800.0


@pytest.fixture(scope="module")
def rolling() -> tuple[Route, Params]:
    """A 300 m climb between two flats, on a battery that about 40 W empties (a paper rider
    holds v_max on the flat unassisted: the assist counts on the climb)."""
    return hill_route(6000.0, 300.0), Params().replace(battery={"capacity_ah": 0.25})


@pytest.mark.parametrize("regen", [True, False])
def test_the_calibrated_assist_is_the_smallest_that_empties_the_battery(rolling, regen,
                                                                        monkeypatch) -> None:
    route, p = rolling
    s = SimSettings(dt_s=1.0)
    steps: list[float] = []

    def counted(*args, **kwargs):
        steps.append(args[3].dt_s)
        return simulate(*args, **kwargs)

    monkeypatch.setattr(ev, "simulate", counted)
    cfg, res = calibrate_even_assist(route, p, ev.EvenConfig(regen_at_limit=regen), s)
    monkeypatch.undo()
    # one coarse estimate first, then the search's rides, all at the step asked for
    assert steps[0] == 4.0 and set(steps[1:]) == {1.0} and len(steps) <= 6
    assert res.stats is not None and res.stats.dt_s == 1.0
    assert cfg.p_assist_w is not None and 0.0 < cfg.p_assist_w < p.motor.p_motoring_max_w
    assert res.plan.summary["final_soc"] <= SOC_TOL  # the ride returned is the calibrated one
    assert res.plan.summary["strategy_settings"]["p_assist_w"] == cfg.p_assist_w
    short = dataclasses.replace(cfg, p_assist_w=cfg.p_assist_w - ev.ASSIST_TOL_W)
    left = simulate(route, p, EvenPacingStrategy(short), s)
    assert left.plan.summary["final_soc"] > SOC_TOL  # a watt less leaves energy over


def test_an_empty_battery_has_nothing_to_spend(rolling) -> None:
    route, p = rolling
    empty = p.replace(initial={"soc": SOC_TOL})
    cfg, res = calibrate_even_assist(route, empty, ev.EvenConfig(regen_at_limit=False),
                                     SimSettings(dt_s=1.0))
    assert cfg.p_assist_w == 0.0 and res.plan.summary["final_soc"] == pytest.approx(SOC_TOL)


@pytest.mark.slow  # the even strategy calibrated on the climb, about 5.5 s
def test_on_the_climb_with_regeneration_the_assist_lasts_the_whole_ride(climb_route) -> None:
    """The climb's last 1.5 km descend: a ride that empties the battery on the climb refills it
    there by regenerating at v_max and finishes with SOC over the tolerance. Judged by its final
    SOC such a ride looked as if it had energy to spare, and the search ran up to P_max (800 W:
    empty at km 12.6 of 20, 0:35:36, slower than even-no-regen); judged by its lowest SOC, the
    calibrated ride holds its assist to the finish and a slightly larger one runs empty."""
    p = load_rider("trained-amateur").apply(Params())  # the command line's default rider
    s = SimSettings()
    cfg, res = calibrate_even_assist(climb_route, p, ev.EvenConfig(regen_at_limit=True), s)
    assert cfg.p_assist_w is not None and 0.0 < cfg.p_assist_w < 0.9 * p.motor.p_motoring_max_w
    soc = res.log["soc"].to_numpy()
    assert res.finished and res.counters["battery_limited_steps"] == 0  # never ran empty
    assert 0.0 < soc.min() <= SOC_TOL  # ... though its lowest SOC uses the battery up
    assert res.plan.summary["final_soc"] > SOC_TOL  # (the descent's regeneration at the end)
    more = dataclasses.replace(cfg, p_assist_w=cfg.p_assist_w + 10.0)
    over = simulate(climb_route, p, EvenPacingStrategy(more), s)
    x, soc_over = over.log["distance_m"].to_numpy(), over.log["soc"].to_numpy()
    empty = np.flatnonzero(soc_over < 1e-6)
    assert over.counters["battery_limited_steps"] > 0 and empty.size  # it runs empty ...
    assert x[empty[0]] < climb_route.total_distance_m - 1000.0  # ... before the finish
    less = dataclasses.replace(cfg, p_assist_w=cfg.p_assist_w - ev.ASSIST_TOL_W)
    under = simulate(climb_route, p, EvenPacingStrategy(less), s)
    assert under.log["soc"].min() > SOC_TOL  # a watt less never comes near empty
