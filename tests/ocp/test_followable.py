"""A plan a rider can follow (issue 23, item 5): with ``limits.rider_step_max_w`` the NLP's
rider power changes by at most that between neighbouring rows of steady grade (a path
constraint on each interval and the one before it), and with ``limits.climb_min_power_w``
rider and motor never both coast on a climb; without them the plan is the fastest one, and
summary.json counts its steps either way."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.metrics.followable import rider_power_steps
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route


def _rolling() -> Route:
    """A rolling road: 6 km of rises and dips of 2-8 %."""
    x = np.linspace(0.0, 6000.0, 13)
    z = np.array([0, 30, 20, 60, 50, 110, 100, 130, 95, 150, 140, 170, 165], dtype=float)
    return Route.from_profile(x, z, name="rolling", step_m=10.0)


@pytest.fixture(scope="module")
def plans() -> dict:
    base = load_rider("trained-amateur").apply(Params())
    smooth = base.replace(limits={"rider_step_max_w": 50.0, "climb_min_power_w": 50.0})
    s = OcpSettings(dx_m=50.0)
    return {"free": solve_route(_rolling(), base, s), "smooth": solve_route(_rolling(), smooth, s)}


def test_the_limited_plan_has_no_jump_over_50_w_at_steady_grade(plans: dict) -> None:
    res = plans["smooth"]
    assert res.transcription.n_states == 3  # the step limit has no state of its own
    t = res.plan.table
    steps = rider_power_steps(t, "nlp", {"rider_step_max_w": 50.0, "climb_min_power_w": 50.0})
    assert steps["jumps_over_step"] == 0 and steps["zero_rows_on_climbs"] == 0
    assert steps["largest_steady_grade_jump_w"] <= 50.0 + 1e-3
    p, g = t["p_rider_w"].to_numpy(), t["grade"].to_numpy()
    climb = g[:-1] > 0.02
    assert np.all(p[:-1][climb] + t["p_em_w"].to_numpy()[:-1][climb] >= 50.0 - 0.5)
    assert "enforced by the NLP" in steps["how"]


def test_without_limits_the_plan_is_the_fastest_and_its_steps_are_counted(plans: dict) -> None:
    free, smooth = plans["free"], plans["smooth"]
    assert free.transcription.n_states == 3
    steps = rider_power_steps(free.plan.table)
    assert not steps["limited"] and "not limited" in steps["how"]
    # the limits cost little time on this road (the NLP is local: within 1 %)
    t0, t1 = (r.plan.summary["travel_time_s"] for r in (free, smooth))
    assert abs(t1 - t0) < 0.01 * t0


def test_the_counts_on_a_hand_made_table_and_what_each_method_says() -> None:
    import pandas as pd

    t = pd.DataFrame({"p_rider_w": [200.0, 260.0, 250.0, 0.0, 0.0, 100.0],
                      "grade": [0.05, 0.052, 0.055, 0.056, 0.03, 0.03],
                      "p_em_w": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]})
    s = rider_power_steps(t)
    # 200 -> 260 (+60 W, 0.2 pt) and 250 -> 0 (0.1 pt) are jumps; 0 -> 0 is not; the last
    # row is the finish; rows 3 and 4 coast on a climb
    assert s["jumps_over_step"] == 2 and s["largest_steady_grade_jump_w"] == 250.0
    assert s["zero_rows_on_climbs"] == 2
    lim = {"rider_step_max_w": 50.0, "climb_min_power_w": 50.0}
    assert "applied by the DP's forward pass" in rider_power_steps(t, "dp", lim)["how"]
    assert "applied by the simulator" in rider_power_steps(t, "sim:even", lim)["how"]
    assert "re-plan's NLP" in rider_power_steps(t, "mpc", lim)["how"]
    assert "enforced by the NLP" in rider_power_steps(t, "nlp", lim)["how"]


LIMITS = {"rider_step_max_w": 50.0, "climb_min_power_w": 50.0}


@pytest.mark.slow  # two DP solves of the rolling road: about 5 s
def test_the_dp_forward_pass_prefers_rides_within_the_limits() -> None:
    from ebike_ocp.dp import solve_route_dp

    base = load_rider("trained-amateur").apply(Params())
    free, smooth = (solve_route_dp(_rolling(), q) for q in (base, base.replace(limits=LIMITS)))
    s_free, s_smooth = (rider_power_steps(r.plan.table, "dp", LIMITS) for r in (free, smooth))
    # one way of riding each stage steps the rider's power from the last row (dp.ride.LIMITED):
    # the free plan's 28 jumps are gone, none over the limit
    assert s_free["jumps_over_step"] > 10 and s_smooth["jumps_over_step"] == 0
    assert s_smooth["largest_steady_grade_jump_w"] <= 50.0 + 1e-6
    assert s_smooth["zero_rows_on_climbs"] == 0
    assert smooth.plan.summary["forward_stages_by_way"]["limited"] > 0
    t0, t1 = (r.plan.summary["travel_time_s"] for r in (free, smooth))
    assert 0.0 <= t1 - t0 < 0.01 * t0


def test_the_simulator_limits_its_riders_steps() -> None:
    from ebike_ocp.sim import simulate_strategy

    base = load_rider("trained-amateur").apply(Params())
    free = simulate_strategy(_rolling(), base, "aggressive")
    smooth = simulate_strategy(_rolling(), base.replace(limits=LIMITS), "aggressive")
    assert free.counters["rider_step_limited_steps"] == 0
    assert smooth.counters["rider_step_limited_steps"] > 0
    s_free, s_smooth = (rider_power_steps(r.plan.table, "sim", LIMITS) for r in (free, smooth))
    # what is left is the rider's fatigue cut-off (the force limit falls with SOF)
    assert s_smooth["jumps_over_step"] < s_free["jumps_over_step"] / 3
    assert s_smooth["zero_rows_on_climbs"] == 0 < s_free["zero_rows_on_climbs"]


def test_the_mpc_replans_within_the_limits() -> None:
    from ebike_ocp.mpc import SCENARIOS, MpcConfig
    from ebike_ocp.sim import SimSettings
    from ebike_ocp.studies.closed_loop import run_mpc

    base = load_rider("trained-amateur").apply(Params())
    runs = [run_mpc(_rolling(), q, SCENARIOS["headwind"], MpcConfig(), SimSettings(dt_s=1.0))
            for q in (base, base.replace(limits=LIMITS))]
    assert all(r.summary["status"] == "finished" for r in runs)
    free, smooth = (rider_power_steps(r.trace.table, "mpc", LIMITS) for r in runs)
    assert smooth["jumps_over_step"] < free["jumps_over_step"] / 2
    assert smooth["largest_steady_grade_jump_w"] < free["largest_steady_grade_jump_w"] / 2


def test_a_replan_steps_from_the_plan_it_replaces(monkeypatch: pytest.MonkeyPatch) -> None:
    """A re-plan on a tail of the ladder starts from the replaced plan's rider power of the
    interval before the tail (an NLP parameter, ``step_from``): at a tail's first interval of
    steady grade a fresher rider than planned (SOF 0.3 of the plan's) steps by the limit, and
    without that parameter by more."""
    from ebike_ocp.ocp.receding import ShrinkingHorizonPlanner

    limited = load_rider("trained-amateur").apply(Params()).replace(limits=LIMITS)
    steps = []
    for known in (True, False):
        planner = ShrinkingHorizonPlanner(_rolling(), limited, OcpSettings(dx_m=70.0),
                                          shrink_ratio=0.5)
        if not known:
            monkeypatch.setattr(planner, "_step_from", lambda tail, base_w: None)  # the fault
        first = planner.initial_plan()
        grade = first.plan.table["grade"].to_numpy()
        steady = [t.offset for t in planner.tails
                  if t.offset > 0 and abs(grade[t.offset] - grade[t.offset - 1]) < 0.01]
        node = steady[0]
        state = first.plan.table[["v_mps", "sof", "soc"]].to_numpy(float)[node] * [1.0, 0.3, 1.0]
        rp = planner.replan(node, state)
        assert rp.converged
        p = rp.plan.table["p_rider_w"].to_numpy()
        steps.append(p[node] - p[node - 1])
    assert abs(steps[0]) <= 50.0 + 1e-3 < abs(steps[1])
