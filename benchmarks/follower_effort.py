"""An ``--effort 0.8`` plan of the critical-power rider on mt-tam-climb ridden by the plan
follower with its default speed tracking, with the power targets held, and with a slower
correction: travel time, W' use (max SOF), mean rider power, clipped steps (docs/goals.md).

    .venv/bin/python benchmarks/follower_effort.py
"""

from __future__ import annotations

import time

import numpy as np

from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import RideGoal, effort_report
from ebike_ocp.routes import load_route
from ebike_ocp.sim import PlanFollower, simulate
from ebike_ocp.sim.strategies.follower import FollowerConfig
from ebike_ocp.support.durations import format_duration

EFFORT = 0.8


def main() -> None:
    cp = load_rider("trained-amateur").apply(Params())
    route = load_route("mt-tam-climb")
    t0 = time.perf_counter()
    plan = solve_goal(route, cp, OcpSettings(refine_rounds=0, measure_secondary_cost=False),
                      RideGoal("effort", effort=EFFORT)).plan
    print(f"plan {format_duration(plan.travel_time_s)}, max SOF {plan.table['sof'].max():.3f} "
          f"({time.perf_counter() - t0:.0f} s solve)")
    for name, cfg in (("follower (tau 5 s)", FollowerConfig()),
                      ("power targets held", FollowerConfig(correct_rider=False)),
                      ("follower (tau 20 s)", FollowerConfig(tau_s=20.0))):
        ride = simulate(route, cp, PlanFollower(plan, cfg)).plan
        t = ride.table
        r = effort_report(cp, EFFORT, t, work_rel_tol=0.01, sof_tol=0.02)
        at = float(t["distance_m"].to_numpy()[np.argmax(t["sof"].to_numpy())]) / 1000.0
        print(f"  {name:20s} {format_duration(ride.travel_time_s)}, max SOF {r['max_sof']:.3f} "
              f"(at {at:.1f} km), mean {r['mean_rider_power_w']:.1f} W, clipped steps "
              f"{ride.summary.get('clipped_steps')}, bound kept: {'yes' if r['ok'] else 'NO'}")


if __name__ == "__main__":
    main()
