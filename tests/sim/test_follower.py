"""Riding an NLP plan in the simulator reproduces its travel time."""

from __future__ import annotations

import pytest

from ebike_ocp.checks.reintegration import constraint_report
from ebike_ocp.params import Params
from ebike_ocp.sim import PlanFollower, SimSettings, energy_account, simulate
from ebike_ocp.sim.strategies.follower import FollowerConfig


@pytest.fixture(scope="module")
def nlp_plan(climb_result):
    return climb_result.plan  # tests/conftest.py: the climb at dx 125 m, refined


@pytest.mark.parametrize("drivetrain", ["smooth", "gears"])
def test_follower_reproduces_nlp_travel_time(climb_route, nlp_plan, drivetrain):
    """On the terrain the plan was solved on (the route on its 125 m mesh) within 1 %."""
    p = Params()
    mesh_route = climb_route.resample(125.0)
    res = simulate(mesh_route, p, PlanFollower(nlp_plan), SimSettings(drivetrain=drivetrain))
    assert res.finished
    assert res.plan.travel_time_s == pytest.approx(nlp_plan.travel_time_s, rel=0.01)
    assert not any(constraint_report(res.plan, p).values())


def test_follower_on_the_full_resolution_route(climb_route, nlp_plan):
    """On the 10 m route the plan never saw, it still finishes within a few per cent."""
    res = simulate(climb_route, Params(), PlanFollower(nlp_plan), SimSettings())
    assert res.finished
    assert res.plan.travel_time_s == pytest.approx(nlp_plan.travel_time_s, rel=0.03)


def test_nlp_plan_energy_account(nlp_plan):
    acct = energy_account(nlp_plan, Params())
    assert acct.battery_residual_rel < 1e-4


def test_follower_rejects_a_plan_for_another_route(nlp_plan):
    from ebike_ocp.errors import InputError
    from ebike_ocp.routes import Route

    other = Route.from_profile([0.0, 5000.0], [0.0, 0.0])
    with pytest.raises(InputError):
        simulate(other, Params(), PlanFollower(nlp_plan), SimSettings())


def _eu_follower(command_w: float, p_em_w: float, p_rider_w: float, soc: float = 0.8,
                 config: FollowerConfig | None = None) -> PlanFollower:
    """A follower of a two-row plan on the EU pedelec (cut-off 25 km/h, 2 km/h taper,
    ratio 3.4), its context set."""
    import pandas as pd

    from ebike_ocp.params import with_ebike
    from ebike_ocp.plan.plan import Plan
    from ebike_ocp.sim.cadence_table import CadenceTable
    from ebike_ocp.sim.strategy import StrategyContext

    p = with_ebike(Params(), "eu-pedelec")
    from ebike_ocp.plan.plan import PLAN_COLUMNS

    table = pd.DataFrame({c: [0.0, 0.0] for c in PLAN_COLUMNS})
    table["distance_m"], table["v_mps"] = [0.0, 1000.0], [6.5, 6.5]
    table["p_rider_w"], table["p_em_w"] = [p_rider_w] * 2, [p_em_w] * 2
    table["p_motor_command_w"] = [command_w] * 2
    table["soc"] = [soc, soc]
    f = PlanFollower(Plan(table=table, summary={"method": "nlp"}), config)
    f.reset(StrategyContext(params=p, total_distance_m=1000.0, dt_s=0.5,
                            cadence=CadenceTable(p, "smooth")))
    return f


def _observe(v_mps: float):
    from ebike_ocp.sim.strategy import Observation

    return Observation(t_s=0.0, x_m=500.0, v_mps=v_mps, sof=0.2, soc=0.8, grade=0.03,
                       headwind_mps=0.0, cadence_radps=9.0, gear_ratio=2.0, f_max_n=900.0)


def test_near_the_cut_off_the_follower_holds_the_plans_command_not_its_assist() -> None:
    """The plan's 300 W command, delivered as 150 W at the row's first instant (6.5 m/s, in
    the taper), gives the drive's fade at the actual speed: more assist to a bicycle slower
    than planned, none above the cut-off (less the speed correction, which is small here:
    the speeds are the plan's but for the test's 0.01 m/s)."""
    from ebike_ocp.model import motor_model

    follower = _eu_follower(command_w=300.0, p_em_w=150.0, p_rider_w=200.0)
    fade = motor_model(follower.params).command_fade
    slow, fast = follower.control(_observe(6.2)), follower.control(_observe(7.0))
    assert fade(6.2) > fade(6.5) > fade(7.0) == 0.0
    assert slow.p_em_w is not None and fast.p_em_w is not None
    assert slow.p_em_w > 300.0 * float(fade(6.5)) + 20.0  # more than the row's 150 W
    assert fast.p_em_w == 0.0  # above 25 km/h the drive gives nothing


def test_what_the_motor_cannot_take_goes_to_the_rider() -> None:
    """A slower bicycle at the assist ratio's limit: the motor is held at 3.4 x eta x rider
    power, and the rest of the speed correction goes to the rider (before: to a motor
    capped only at its peak, which the drive then clipped, and the correction was lost)."""
    follower = _eu_follower(command_w=0.0, p_em_w=200.0, p_rider_w=65.0)
    p = follower.params
    cmd = follower.control(_observe(5.5))  # 1 m/s slower than planned, far below the cut-off
    cap = 3.4 * p.bike.drivetrain_efficiency * 65.0
    assert cmd.p_em_w == pytest.approx(cap)
    assert cmd.p_rider_w is not None and cmd.p_rider_w > 65.0 + 50.0


@pytest.mark.parametrize(("plan_soc", "more_assist"), [(0.82, False), (0.78, True)])
def test_the_battery_is_held_to_the_plans_budget(plan_soc: float, more_assist: bool) -> None:
    """The measured SOC 0.80 where the plan has 0.82: 2 % of the 482 Wh drawn ahead of the
    plan, given back over the next 2 km by less assist; where the plan has 0.78, 2 % left
    over, spent by more (up to the motor's limit). The rider's power is not moved for it."""
    plain = _eu_follower(0.0, 150.0, 200.0, soc=plan_soc,
                         config=FollowerConfig(soc_horizon_m=0.0))
    budget = _eu_follower(0.0, 150.0, 200.0, soc=plan_soc)
    obs = _observe(6.0)  # SOC 0.8
    a, b = plain.control(obs), budget.control(obs)
    assert a.p_rider_w == b.p_rider_w
    assert a.p_em_w is not None and b.p_em_w is not None
    over_j = (plan_soc - 0.8) * budget.motor.energy_capacity_j()
    cap = float(budget.motor.motoring_limit_w(6.0, 200.0))
    assert b.p_em_w == pytest.approx(min(a.p_em_w - over_j * 6.0 / 2000.0, cap))
    assert (b.p_em_w > a.p_em_w) == more_assist


def test_the_rows_assist_mode_caps_what_the_motor_is_sent() -> None:
    """A plan row in the EU pedelec's `eco` mode (ratio 0.6): the follower sends the motor
    at most 0.6 x eta x the rider's power, as the simulated drive holds it, and the rest of a
    speed correction to the rider."""
    follower = _eu_follower(command_w=0.0, p_em_w=50.0, p_rider_w=100.0)
    follower.modes = ["eco", "eco"]
    p = follower.params
    cmd = follower.control(_observe(5.5))  # slower than planned: more assist asked
    assert cmd.p_em_w == pytest.approx(0.6 * p.bike.drivetrain_efficiency * 100.0)
    assert cmd.p_rider_w is not None and cmd.p_rider_w > 100.0
