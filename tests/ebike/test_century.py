"""The issue's must-show on the bundled century with the EU pedelec and a realistic rider, the
trained amateur (slow: the fastest ride about 9 minutes under load, the DP at half the default
speed spacing about 20, the target-time goal about as long as the fastest ride)."""

from __future__ import annotations

import pytest

from ebike_ocp.checks.assist import PEDAL_TOL_W, assist_above_cutoff_rows, assist_report
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.errors import InfeasibleError
from ebike_ocp.model.assist import ratio_bound, ratio_power_limit_w
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import RideGoal, rider_work_j
from ebike_ocp.routes import load_route
from ebike_ocp.sim import PlanFollower, simulate
from ebike_ocp.support.durations import format_duration

pytestmark = pytest.mark.slow
EU = with_ebike(load_rider("trained-amateur").apply(Params()), "eu-pedelec")
#: The most assist the ratio allows a rider delivering the assist check's pedal tolerance, W.
NEAR_ZERO_ASSIST_W = float(ratio_power_limit_w(PEDAL_TOL_W, ratio_bound(EU.motor), EU)) + 1e-6


@pytest.fixture(scope="module")
def century():
    return load_route("mt-tam-century")


@pytest.fixture(scope="module")
def nlp_result(century):
    return solve_goal(century, EU, OcpSettings(), RideGoal())


@pytest.fixture(scope="module")
def nlp(nlp_result):
    return nlp_result.plan


def test_century_rules_hold_in_nlp_dp_and_simulator(century, nlp) -> None:
    # the DP at half the default speed spacing: the cut-off's taper is 2 km/h wide, the default
    # grid's step 1.6 km/h (benchmarks/ebike_dp_gap.py: +0.668 % at 0.44 m/s, +0.467 % at 0.22)
    dp = solve_route_dp(century, EU, DPSettings(dv_mps=0.22)).plan
    sim = simulate(century, EU, PlanFollower(nlp)).plan
    for plan in (nlp, dp, sim):
        assert assist_above_cutoff_rows(plan, EU) > 100
        r = assist_report(plan, EU)
        assert r["assist above the cut-off (W)"] <= 1.0
        assert r["motor above its peak (W)"] <= 1e-6
        assert r["assist above the ratio (W)"] <= 1.0
        # a row whose rider delivers under the check's 1 W pedal tolerance may still carry
        # the assist the ratio gives that little power (0.485 W of rider -> 1.57 W at 340 %):
        # "without pedalling" is assist beyond that
        assert r["assist without pedalling (W)"] <= NEAR_ZERO_ASSIST_W
        assert r["regeneration on a drive that cannot (W)"] <= 1e-6
    # Both ride the route at 10 m with v <= v_max along it (the DP on 50 m stages, its forward
    # pass a feedback law on the road, dp/ride.py). The band: within 0.5 %; the DP may
    # not be faster than the NLP beyond its grid error.
    assert -0.003 < dp.travel_time_s / nlp.travel_time_s - 1.0 < 0.005


def test_century_target_time(century, nlp_result) -> None:
    # the fastest ride is solved once (the fixture); both goals start from it. The least-work
    # NLP is solved on the uniform mesh first, then on the fastest ride's refined one (issue 13:
    # from the fastest ride on the refined mesh IPOPT stopped at 1000 iterations)
    nlp = nlp_result.plan
    t_min = nlp.travel_time_s
    slow = solve_goal(century, EU, OcpSettings(),
                      RideGoal("target-time", target_time_s=1.1 * t_min), fastest=nlp_result).plan
    assert slow.converged and slow.summary["status"] == "locally_optimal"
    assert abs(slow.travel_time_s / (1.1 * t_min) - 1.0) < 0.005
    assert rider_work_j(slow.table) < rider_work_j(nlp.table)
    with pytest.raises(InfeasibleError, match=format_duration(t_min)):
        solve_goal(century, EU, OcpSettings(), RideGoal("target-time", target_time_s=0.9 * t_min),
                   fastest=nlp_result)
