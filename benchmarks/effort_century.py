"""``--effort X`` with a critical-power rider on the bundled century (issue 13, item 4).

Plans the century at each effort (default 1.0 and 0.8) for a rider preset (default
trained-amateur) and prints, per plan: travel time, mean rider power against the rider's power
for the ride's duration (the power-duration curve), W' use (max SOF), battery used, the
plan's mean-maximal power against X times the curve, and the same effort check on the plan
ridden in the simulator: by its plan follower's default for an effort plan ("ridden": the rider
holds the plan's power targets, the motor alone tracks the speed, ``FollowerConfig.for_plan``)
and, for comparison, with the rider in the speed loop ("tracked": tau 5 s, the default of every
other plan); both rides with the simulator's gears, checked within 1 % of the rider's work and
0.02 of SOF.

    .venv/bin/python benchmarks/effort_century.py [--rider trained-amateur] [--ebike paper]
        [--effort 1.0 0.8]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ebike_ocp.model import rider_model
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import RideGoal, effort_report
from ebike_ocp.riders.mmp import duration_grid_s, mean_maximal_power_w
from ebike_ocp.routes import DEFAULT_ROUTE, load_route
from ebike_ocp.sim import PlanFollower, simulate
from ebike_ocp.sim.strategies.follower import FollowerConfig
from ebike_ocp.support.durations import format_duration

RIDDEN_WORK_REL_TOL = 0.01  # a ride of the plan follows it only to within its time ...
RIDDEN_SOF_TOL = 0.02  # ... and the same power held longer spends more W'



def mmp_over_curve(table, rider, effort: float) -> tuple[float, float]:
    """The largest ratio of the plan's mean-maximal power to X times the rider's curve, and
    the duration where it is reached, s."""
    t = table["time_s"].to_numpy()
    d = duration_grid_s(float(t[-1]), 10.0)
    mmp = mean_maximal_power_w(t, table["p_rider_w"].to_numpy(), d)
    ratio = mmp / (effort * np.asarray(rider.power_for_duration_w(d), dtype=float))
    i = int(np.argmax(ratio))
    return float(ratio[i]), float(d[i])


def line(name: str, p: Params, effort: float, plan) -> str:
    ridden = name != "plan"
    r = effort_report(p, effort, plan.table, work_rel_tol=RIDDEN_WORK_REL_TOL if ridden else 0.0,
                      sof_tol=RIDDEN_SOF_TOL if ridden else 0.0)
    km = float(plan.table["distance_m"].iloc[-1]) / 1000.0
    hh = plan.travel_time_s / 3600.0
    return (f"  {name:7s} {format_duration(plan.travel_time_s)} {km / hh:5.1f} km/h, mean "
            f"{r['mean_rider_power_w']:5.1f} W = {r['mean_power_over_power_for_duration']:.3f} "
            f"x PD({format_duration(plan.travel_time_s)}) {r['power_for_duration_w']:.0f} W, "
            f"max SOF (W' used) {r['max_sof']:.3f} (bound {r['sof_max']:.2f}), "
            f"bound kept: {'yes' if r['ok'] else 'NO'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rider", default="trained-amateur")
    ap.add_argument("--ebike", default="paper")
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--effort", type=float, nargs="+", default=[1.0, 0.8])
    args = ap.parse_args()
    spec = load_rider(args.rider)
    p = with_ebike(spec.apply(Params()), args.ebike)
    route = load_route(args.route)
    rider = rider_model(p)
    print(spec.headline())
    print(f"bike {args.ebike}; route {route.name}; effort means: {rider.effort_meaning}")
    for x in args.effort:
        t0 = time.perf_counter()
        plan = solve_goal(route, p, OcpSettings(), RideGoal("effort", effort=x)).plan
        wall = time.perf_counter() - t0
        s = plan.summary
        print(f"--effort {x:g}: {s['status']} ({s['solver_status']}), {wall:.0f} s wall "
              f"(measured under load), battery used {s['battery_used_wh']:.0f} Wh, rider work "
              f"{s['rider_work_wh']:.0f} Wh")
        print(line("plan", p, x, plan))
        ratio, at = mmp_over_curve(plan.table, rider, x)
        print(f"         plan MMP / (X PD): max {ratio:.3f} at {format_duration(at)} "
              f"(the bound is on the whole ride; shorter windows may go above X)")
        # the simulator's plan follower as it rides an effort plan (the rider's power targets
        # held), and with the rider in the speed loop as it rides every other plan
        ridden = simulate(route, p, PlanFollower(plan)).plan
        print(line("ridden", p, x, ridden))
        tracked = simulate(route, p, PlanFollower(plan, FollowerConfig())).plan
        print(line("tracked", p, x, tracked))


if __name__ == "__main__":
    main()
