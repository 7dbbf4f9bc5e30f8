"""The re-plan's clock: a re-plan starts at the ride's measured time, not at the time the plans
before it expected at that node (the ridden intervals are frozen at the old plan's), and the
MPC reports its planned finish on the ride's clock."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.mpc import SCENARIOS, MpcConfig
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.receding import ShrinkingHorizonPlanner
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings
from ebike_ocp.studies.closed_loop import run_mpc

NO_WALL_LIMIT_S = 3600.0


@pytest.fixture(scope="module")
def cp_params() -> Params:
    """The default rider: his CP declines after 30 min (the NLP's elapsed-time reference)."""
    return load_rider("trained-amateur").apply(Params())


def _time_from(plan, node: int) -> float:
    t = plan.column("time_s")
    return float(t[-1] - t[node])


def test_replan_takes_the_decline_at_the_measured_time(short_climb: Route,
                                                       cp_params: Params) -> None:
    planner = ShrinkingHorizonPlanner(short_climb, cp_params, OcpSettings(dx_m=250.0),
                                      max_wall_time_s=NO_WALL_LIMIT_S, max_iter=500)
    first = planner.initial_plan()
    assert first.plan.converged
    node = 6
    state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[node]
    t_node = float(first.plan.column("time_s")[node])
    # the ride on the plan's own clock: the same re-plan as without a clock
    own = planner.replan(node, state, t_s=t_node)
    same = planner.replan(node, state)
    assert own.converged and same.converged
    assert _time_from(own.plan, node) == pytest.approx(_time_from(same.plan, node), rel=1e-6)
    # three hours late at the node: CP(t) has declined by about 40 W, the rest is slower
    late = planner.replan(node, state, t_s=t_node + 3 * 3600.0)
    assert late.converged
    assert _time_from(late.plan, node) > 1.02 * _time_from(own.plan, node)
    p_late = late.plan.column("p_rider_w")[node:-1]
    p_own = own.plan.column("p_rider_w")[node:-1]
    assert np.mean(p_late) < np.mean(p_own) - 10.0


def test_planned_finish_is_on_the_ride_clock(climb_route: Route) -> None:
    """Under a headwind the ride falls behind its plans: every re-plan's planned finish lies
    after the moment it was made, and the last one's near the ride's finish (on the plans'
    own clock it was 2082 s at 2112 s into a 2200 s ride)."""
    p = load_rider("trained-amateur").apply(Params())
    cfg = MpcConfig(dx_m=250.0, replan_every_m=1000.0, max_wall_time_s=NO_WALL_LIMIT_S)
    run = run_mpc(climb_route, p, SCENARIOS["headwind"], cfg, SimSettings(dt_s=1.0))
    assert run.summary["status"] == "finished" and run.records
    for rec in run.records:
        assert rec.planned_finish_s > rec.t_s
    last = run.records[-1]
    assert last.planned_finish_s == pytest.approx(run.summary["travel_time_s"], rel=0.01)
