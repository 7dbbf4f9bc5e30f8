"""Issue 20's must-show: a default plan ridden open loop at 1 m steps on the road.

Plans ROUTE (default the bundled century) with the default settings, rider and bike (or
``--ebike NAME``), then holds each interval's controls and rides the route itself at 1 m
resolution (``checks.along_road_check(plan, params, route, road_step_m=1, step_m=1)``).
Prints the travel time, IPOPT iterations, intervals, the solve's CPU time, the highest speed
of that ride against the cap (m/s and %) and the plan's rows that assist while braking.

Run: ``python benchmarks/cap_at_1m.py [ROUTE] [--ebike NAME]`` (~10 s for the century).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ebike_ocp.checks.reintegration import along_road_check
from ebike_ocp.cli.common import resolve_rider_params, resolve_route
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp.refine import ASSIST_THRESHOLD_W, BRAKE_THRESHOLD_N  # the audit's


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("route", nargs="?", default=None)
    ap.add_argument("--ebike", default=None)
    args = ap.parse_args()
    route = resolve_route(args.route)
    params, _ = resolve_rider_params(None, None, ebike=args.ebike)
    t0 = time.process_time()
    plan = solve_route(route, params, OcpSettings()).plan
    cpu_s = time.process_time() - t0
    ride = along_road_check(plan, params, route, road_step_m=1.0, step_m=1.0)
    v_max = params.limits.v_max_mps
    table = plan.table
    fights = int(np.sum((table["p_em_w"].to_numpy()[:-1] > ASSIST_THRESHOLD_W)
                        & (table["brake_n"].to_numpy()[:-1] > BRAKE_THRESHOLD_N)))
    s = plan.summary
    bike = args.ebike or "default bike"
    print(f"{route.name} ({bike}): travel time {plan.travel_time_s:,.1f} s, "
          f"{s.get('iterations_total', s.get('iterations'))} iterations, {s['n_intervals']} "
          f"intervals, solve {cpu_s:.1f} s CPU")
    print(f"ridden open loop at 1 m: highest speed {ride.max_v_mps:.3f} m/s, "
          f"{100 * (ride.max_v_mps / v_max - 1):+.2f} % of the {v_max:.3f} m/s cap; "
          f"rows that assist while braking: {fights}")


if __name__ == "__main__":
    main()
