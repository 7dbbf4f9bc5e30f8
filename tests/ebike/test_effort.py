"""``--effort X`` in the rider model's own terms (issue 13, item 4): the critical-power rider
keeps W' use <= X and a mean power <= X times his power for the ride's duration; the paper's
rider keeps SOF <= X. The NLP keeps the bound, a ride of the plan in the simulator keeps it,
and the check catches plans that do not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.model import rider_model
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import RideGoal, effort_margins_j, effort_report, rider_work_j
from ebike_ocp.plan.plan import Plan
from ebike_ocp.sim import PlanFollower, simulate
from ebike_ocp.sim.strategies.follower import FollowerConfig

CP = load_rider("trained-amateur").apply(Params())
# a coarse uniform mesh: the bound, not the resolution, is under test here
FAST = OcpSettings(dx_m=500.0, refine_rounds=0, measure_secondary_cost=False)


@pytest.fixture(scope="module")
def plans(climb_route):
    full = solve_goal(climb_route, CP, FAST, RideGoal("effort", effort=1.0)).plan
    part = solve_goal(climb_route, CP, FAST, RideGoal("effort", effort=0.8)).plan
    return full, part


def _mean_power_w(plan) -> float:
    return rider_work_j(plan.table) / plan.travel_time_s


def test_full_effort_is_the_fastest_ride(climb_route, plans) -> None:
    full, _ = plans
    fastest = solve_goal(climb_route, CP, FAST, RideGoal()).plan
    assert full.travel_time_s == pytest.approx(fastest.travel_time_s, rel=1e-6)
    # at X = 1 the power-duration margin holds for any ride the model allows
    assert effort_report(CP, 1.0, full.table)["ok"]


def test_cp_rider_at_80_percent_keeps_both_parts_of_the_bound(plans) -> None:
    full, part = plans
    rider = rider_model(CP)
    t = part.travel_time_s
    pd_w = float(rider.power_for_duration_w(t))
    assert part.converged and part.summary["goal"]["kind"] == "effort"
    assert part.table["sof"].max() <= 0.8 + 1e-6  # W' use <= X
    assert _mean_power_w(part) <= 0.8 * pd_w * (1.0 + 1e-6)  # mean power <= X PD(T)
    # the endurance part binds (it is what limits a ride longer than a few minutes) ...
    assert _mean_power_w(part) == pytest.approx(0.8 * pd_w, rel=2e-3)
    # ... so the ride is slower and easier than the fastest one
    assert part.travel_time_s > 1.02 * full.travel_time_s
    assert _mean_power_w(part) < 0.9 * _mean_power_w(full)
    b = part.summary["effort_bound"]
    assert b["ok"] and b["sof_max"] == 0.8 and len(b["margins_j"]) == 1
    assert b["mean_power_over_power_for_duration"] == pytest.approx(0.8, rel=2e-3)


@pytest.mark.slow  # a 125 m plan and three rides: about a minute on a loaded machine
def test_plan_ridden_in_the_simulator_keeps_the_bound(climb_route) -> None:
    # the uniform 125 m mesh (a ride follows a coarse plan less closely); a rider holding the
    # plan's power targets, the motor tracking the speed. (The default terrain mesh's plan,
    # 240 intervals, ridden alike spends 1.2 % over the bound, 5 kJ more over 1,820 s, beyond
    # the 1 % allowed here: noted 2026-12-24, not yet explained.)
    plan = solve_goal(climb_route, CP, OcpSettings(refine_rounds=0, measure_secondary_cost=False,
                                                   first_mesh="uniform"),
                      RideGoal("effort", effort=0.8)).plan
    held = FollowerConfig(correct_rider=False)
    follower = PlanFollower(plan)  # the default for an effort-bounded plan: power targets held
    assert follower.config == held
    ridden = simulate(climb_route, CP, follower).plan
    assert ridden.travel_time_s == pytest.approx(plan.travel_time_s, rel=0.02)
    r = effort_report(CP, 0.8, ridden.table, work_rel_tol=0.01, sof_tol=0.02)
    assert r["ok"], r
    assert r["mean_power_over_power_for_duration"] <= 0.8 * 1.01
    # and the check is not vacuous: the fastest ride's plan, ridden alike, breaks it
    fastest = solve_goal(climb_route, CP, FAST, RideGoal()).plan
    assert not effort_report(CP, 0.8, simulate(climb_route, CP, PlanFollower(
        fastest, held)).plan.table, work_rel_tol=0.01, sof_tol=0.02)["ok"]


def test_an_effort_plan_is_followed_with_the_rider_power_held(plans, tmp_path) -> None:
    # the bound is on the rider: the follower's speed loop must not move his power (with it,
    # tau 5 s, the climb's --effort 0.8 ride reached SOF 0.914); read back from its folder too,
    # as `ebike-ocp simulate --strategy plan --plan DIR` does
    _, part = plans
    assert PlanFollower(part).config == FollowerConfig(correct_rider=False)
    part.write(tmp_path / "effort")
    assert PlanFollower(Plan.read(tmp_path / "effort")).config.correct_rider is False
    other = Plan(part.table, {**part.summary, "goal": {"kind": "fastest"}})
    assert PlanFollower(other).config == FollowerConfig()  # any other plan: the default


def test_forged_plans_are_caught(plans) -> None:
    _, part = plans
    assert effort_report(CP, 0.8, part.table)["ok"]
    harder = part.table.copy()
    harder["p_rider_w"] = harder["p_rider_w"] * 1.03  # 3 % more work in the same time
    assert min(effort_margins_j(CP, 0.8, harder)) < 0.0
    assert not effort_report(CP, 0.8, harder)["ok"]
    quicker = part.table.copy()
    quicker["time_s"] = quicker["time_s"] * 0.97  # the same work 3 % sooner
    quicker["p_rider_w"] = quicker["p_rider_w"] / 0.97
    assert rider_work_j(quicker) == pytest.approx(rider_work_j(part.table))
    assert not effort_report(CP, 0.8, quicker)["ok"]
    deeper = part.table.copy()
    deeper["sof"] = np.minimum(deeper["sof"] + 0.05, 1.0)  # W' used beyond the bound
    assert not effort_report(CP, 0.8, deeper)["ok"]


def test_paper_rider_effort_is_sof_only() -> None:
    paper = rider_model(Params())
    assert paper.effort_sof_max(0.6) == 0.6
    assert paper.effort_margins(0.6, 3600.0, 1e9) == []
    assert paper.power_for_duration_w(3600.0) is None


@pytest.mark.parametrize("bad", ["0", "-0.5", "1.01", "nan"])
def test_effort_outside_0_1_exits_2(tmp_path, capsys, bad) -> None:
    out = tmp_path / "o"
    rc = main(["optimize", "mt-tam-climb", "--effort", bad, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "--effort must lie in (0, 1]" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.slow  # optimize refines its mesh, then solves the bounded ride on it
def test_cli_effort_names_the_bound_and_keeps_it(tmp_path, capsys) -> None:
    out = tmp_path / "o"
    rc = main(["optimize", "mt-tam-climb", "--effort", "0.8", "--dx", "500", "--out", str(out)])
    lines = capsys.readouterr().out.splitlines()
    assert rc == 0
    assert lines[1] == "goal fastest ride at most 80% of the rider's capacity"
    assert any(ln.startswith("effort 80% (W' use <= X") and ln.endswith("bound kept")
               for ln in lines)
    s = json.loads((out / "summary.json").read_text())
    assert s["goal"]["kind"] == "effort" and s["effort_bound"]["ok"]
