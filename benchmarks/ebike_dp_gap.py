"""Benchmark: the DP against the NLP on the bundled century for an e-bike class and a rider,
at one or more DP speed spacings (issue 13's "the DP agrees with the NLP within 0.5 %").

    .venv/bin/python benchmarks/ebike_dp_gap.py [--ebike eu-pedelec] [--rider trained-amateur]
                                                [--dv 0.44,0.22]

Prints the NLP's fastest ride (status, travel time, wall time) and, per speed spacing, the DP's
travel time (its forward pass ridden on the route) and its gap to the NLP. Measured on a loaded
2-core machine (session 6): EU pedelec, trained-amateur, NLP 15,914.6 s (554 s wall); DP dv
0.44 m/s +0.668 % (422 s), dv 0.22 m/s +0.467 % (1,365 s). Wall times are the machine's.
"""

from __future__ import annotations

import argparse
import time

from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.goal import RideGoal
from ebike_ocp.routes import DEFAULT_ROUTE, load_route
from ebike_ocp.support.durations import format_duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--ebike", default="eu-pedelec")
    ap.add_argument("--rider", default="trained-amateur")
    ap.add_argument("--dv", default="0.44,0.22", help="DP speed spacings, m/s, comma-separated")
    args = ap.parse_args()
    route = load_route(args.route)
    params = with_ebike(load_rider(args.rider).apply(Params()), args.ebike)
    t0 = time.perf_counter()
    nlp = solve_goal(route, params, OcpSettings(), RideGoal()).plan
    print(f"{args.route}, {args.ebike}, rider {args.rider}: NLP {nlp.summary['status']}, "
          f"{format_duration(nlp.travel_time_s)} ({nlp.travel_time_s:.1f} s), "
          f"{time.perf_counter() - t0:.0f} s wall", flush=True)
    for dv in (float(x) for x in args.dv.split(",")):
        t0 = time.perf_counter()
        dp = solve_route_dp(route, params, DPSettings(dv_mps=dv)).plan
        gap = 100.0 * (dp.travel_time_s / nlp.travel_time_s - 1.0)
        print(f"  DP dv {dv:.2f} m/s: {format_duration(dp.travel_time_s)} "
              f"({dp.travel_time_s:.1f} s), {gap:+.3f} % against the NLP, "
              f"{time.perf_counter() - t0:.0f} s wall", flush=True)


if __name__ == "__main__":
    main()
