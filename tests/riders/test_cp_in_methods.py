"""The critical-power rider in every method: NLP, DP, simulator, checks, MPC, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.checks.reintegration import constraint_report, integrate_plan
from ebike_ocp.cli import main
from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.dp.solve import solve_route_dp
from ebike_ocp.model.critical_power import power_duration_w
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.riders.mmp import duration_grid_s, mean_maximal_power_w
from ebike_ocp.routes import Route, load_route
from ebike_ocp.sim import SimSettings, simulate_strategy

SPEC = load_rider("trained-amateur")
PARAMS = SPEC.apply(Params())


@pytest.fixture(scope="module")
def climb_plan(short_climb: Route):
    """The CP rider on the climb's first 5 km (7 min) at dx 250 m, refined: the plan's MMP
    peaks at 0.977 of the rider's curve there, it reintegrates within 0.03 % (the whole climb:
    5 s instead of 35 s of solving)."""
    return solve_route(short_climb, PARAMS, OcpSettings(dx_m=250.0)).plan


def plan_mmp_ratio(plan, rider) -> tuple[np.ndarray, np.ndarray]:
    t = plan.table
    d = duration_grid_s(float(t["time_s"].iloc[-1]), 10.0)
    mmp = mean_maximal_power_w(t["time_s"].to_numpy(), t["p_rider_w"].to_numpy(), d)
    return d, mmp / np.asarray(power_duration_w(d, rider), dtype=float)


def test_nlp_plan_stays_under_the_power_duration_curve_and_touches_it(climb_plan) -> None:
    s = climb_plan.summary
    assert s["status"] == "locally_optimal" and s["elapsed_time_reference"]["converged"]
    _, ratio = plan_mmp_ratio(climb_plan, SPEC.cp)
    assert ratio.max() <= 1.02
    assert ratio.max() >= 0.97  # a minimum-time plan spends W' where it pays
    assert climb_plan.table["sof"].max() > 0.95


def test_nlp_plan_passes_the_checks_and_reintegrates(climb_plan) -> None:
    report = constraint_report(climb_plan, PARAMS)
    assert max(report.values()) == 0.0, report
    ri = integrate_plan(climb_plan, PARAMS)
    assert ri.travel_time_rel_error < 0.01  # as for the paper's rider at dx 250 m (0.8 %)


def test_the_cp_rider_is_slower_than_the_papers_and_the_paper_rider_unchanged() -> None:
    """On the whole climb (on its first 5 km, 7 min, W' carries the CP rider to within 2.9 %),
    on the uniform 250 m mesh without the secondary solve: 1.099 x the paper rider's time
    (refined, 1.122 x), 3 s instead of 35 s; neither refinement nor the secondary criterion is
    what this checks."""
    route = load_route("mt-tam-climb")
    fast = OcpSettings(dx_m=250.0, refine_rounds=0, measure_secondary_cost=False)
    paper = solve_route(route, Params(), fast).plan
    cp = solve_route(route, PARAMS, fast).plan
    assert "elapsed_time_reference" not in paper.summary
    assert cp.travel_time_s > 1.05 * paper.travel_time_s  # 260 W CP against 494 W held


def test_simulator_rides_the_cp_rider_within_its_limits() -> None:
    res = simulate_strategy(load_route("mt-tam-climb"), PARAMS, "aggressive",
                            settings=SimSettings(dt_s=1.0))
    t = res.plan.table
    assert res.plan.summary["status"] == "finished"
    assert (t["p_rider_w"] <= t["f_max_n"] * t["cadence_radps"] * PARAMS.bike.crank_length_m
            * 1.001 + 1e-6).all()
    assert t["sof"].between(0.0, 1.0 + 1e-9).all()


@pytest.mark.slow  # a DP and two NLPs on the climb for each rider: about 10 s
def test_dp_and_nlp_agree_with_the_cp_rider_as_with_the_papers() -> None:
    """Issue 12's must-show: both ride the route at 10 m with v <= v_max along it (issue
    10), the DP on its own 50 m stages, its forward pass a feedback law on the road
    (dp/ride.py), within 0.5 % of each other. Measured +0.24 % on 2026-12-24 (1773.7 s
    against 1769.5 s; +0.27 % on the uniform first mesh before, +0.84 % before the DP's SOC
    grid was halved to 0.012 and its rider powers held CP, docs/model.md); the paper's rider
    +0.30 %. The DP must not be faster beyond its grid
    error, and the time reference has converged.

    In the default suite though it takes about 70 s (so CI checks the must-show): a figure of
    the whole climb. On its first 5 km the gap is +0.54 % (the paper's rider +0.52 %), the DP's
    start and finish weighing more on 7 minutes, and the DP alone takes most of the time on
    either route."""
    route = load_route("mt-tam-climb")
    nlp = solve_route(route, PARAMS, OcpSettings(dx_m=125.0)).plan
    dp = solve_route_dp(route, PARAMS, DPSettings()).plan
    ref = dp.summary["elapsed_time_reference"]
    assert ref["converged"] and ref["passes"] >= 2
    gap = dp.travel_time_s / nlp.travel_time_s - 1.0
    assert -0.003 < gap <= 0.005


def test_mpc_replans_with_the_cp_rider(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                       short_climb_csv: Path) -> None:
    out = tmp_path / "mpc"
    code = main(["mpc", str(short_climb_csv), "--rider", "trained-amateur", "--scenario",
                 "rider-weak", "--replan-every", "800", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0, text
    # the first lines: the bike, the goal, then the rider
    lines = text.splitlines()
    assert lines[0].startswith("bike ") and lines[1].startswith("goal ")
    assert lines[2].startswith("rider: trained-amateur (critical power: CP 260 W")
    s = json.loads((out / "summary.json").read_text())
    assert s["replans"] >= 5 and s["status"] == "finished"
    assert set(s["rider_factor_estimate"]) == {"CP", "W'"}
    # the weak plant (CP x 0.8) is identified as weaker than nominal from measured power
    assert s["rider_factor_estimate"]["CP"] < 1.0
    assert s["rider"]["model"] == "critical-power"
    assert s["goal"]["kind"] == "fastest" and s["ebike"]["name"] == "paper"


def test_cli_optimize_names_the_rider_and_writes_its_power_duration_curve(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], short_climb_csv: Path
) -> None:
    out = tmp_path / "out"
    assert main(["optimize", str(short_climb_csv), "--dx", "500", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("bike ") and lines[1].startswith("goal ")
    first = lines[2]  # after the bike and the goal
    assert "trained-amateur" in first and "CP 260 W" in first and "W' 20.0 kJ" in first
    s = json.loads((out / "summary.json").read_text())
    r = s["rider"]
    assert r["model"] == "critical-power" and r["parameters"]["cp_w"] == 260.0
    pd = np.array(r["power_duration"])
    assert pd[0, 0] == 5.0 and pd[-1, 0] == pytest.approx(s["travel_time_s"], abs=1.0)
    assert np.all(np.diff(pd[:, 1]) <= 0.0)


def test_cli_rider_paper_reproduces_the_paper_rider(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str],
                                                    short_climb_csv: Path,
                                                    short_climb: Route) -> None:
    out = tmp_path / "out"
    assert main(["optimize", str(short_climb_csv), "--dx", "500", "--rider", "paper",
                 "--out", str(out)]) == 0
    capsys.readouterr()
    s = json.loads((out / "summary.json").read_text())
    plan = solve_route(short_climb, Params(), OcpSettings(dx_m=500.0)).plan
    assert s["travel_time_s"] == pytest.approx(plan.travel_time_s, rel=1e-9)
    assert s["rider"]["model"] == "force-fatigue" and s["params"]["rider"]["mvc_n"] == 1000.0


@pytest.mark.parametrize("command", ["optimize", "dp", "simulate", "compare", "validate", "mpc"])
def test_a_bad_rider_exits_2_on_every_command(command: str, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[rider]\nmass_kg = 70\ncp_w = 5000\n")
    out = tmp_path / "out"
    assert main([command, "mt-tam-climb", "--rider", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rider.cp_w" in err and "5000" in err
    assert not out.exists()
    assert main([command, "mt-tam-climb", "--rider", "nobody", "--out", str(out)]) == 2


@pytest.mark.slow
def test_century_with_the_trained_amateur_is_believable() -> None:
    """The issue's must-show on the bundled century (benchmarks/cp_rider_century.py prints the
    same figures): the plan's mean-maximal power stays at or below the rider's power-duration
    curve at every duration from 10 s to the ride (2 %) and touches it; 4-hour power at most 92 %
    of 1-hour power; a travel time between the recorded unassisted ride's 6:23 moving time and
    what a world-class rider would do; DP and NLP within main's band (not re-measured)."""
    route = load_route("mt-tam-century")
    r = SPEC.cp
    assert float(power_duration_w(14400.0, r)) <= 0.92 * float(power_duration_w(3600.0, r))
    nlp = solve_route(route, PARAMS, OcpSettings()).plan
    _, ratio = plan_mmp_ratio(nlp, r)
    assert ratio.max() <= 1.02 and ratio.max() >= 0.98
    hours = nlp.travel_time_s / 3600.0
    assert 3.8 < hours < 6.4
    dp = solve_route_dp(route, PARAMS, DPSettings()).plan
    # not re-measured on the century since the DP rides on 50 m stages (the climb: +0.84 %)
    assert -0.005 < dp.travel_time_s / nlp.travel_time_s - 1.0 < 0.035
    _, ratio_dp = plan_mmp_ratio(dp, r)
    assert ratio_dp.max() <= 1.02
