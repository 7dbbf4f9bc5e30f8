"""Benchmark: the collocation NLP on the bundled century at several mesh steps.

Prints, per mesh step: intervals, variables, build time, solve time, their sum, IPOPT
iterations and status, travel time, and the change of travel time against the previous
(coarser) step. Run: ``python benchmarks/nlp_century.py [--dx 125 50] [--repeat 3]``.
The best of ``--repeat`` runs is reported (the machine's other load only slows a run).
"""

from __future__ import annotations

import argparse
import time

from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.routes import DEFAULT_ROUTE, load_route
from ebike_ocp.support.durations import format_duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--dx", type=float, nargs="+", default=[125.0, 50.0])
    ap.add_argument("--degree", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    t0 = time.perf_counter()
    route = load_route(args.route)
    print(f"route {route.name}: {route.total_distance_m / 1000:.1f} km, "
          f"{route.climbing_m:.0f} m climbing (loaded in {time.perf_counter() - t0:.2f} s)")
    print(f"{'dx_m':>7} {'N':>5} {'vars':>6} {'build_s':>8} {'solve_s':>8} {'total_s':>8} "
          f"{'iter':>5} {'status':>8} {'travel':>8} {'change':>8}")
    previous = None
    params = Params()
    for dx in args.dx:
        best = None
        for _ in range(args.repeat):
            s = solve_route(route, params, OcpSettings(dx_m=dx, degree=args.degree),
                            raise_on_failure=False).plan.summary
            total = s["build_time_s"] + s["guess_time_s"] + s["solve_time_s"]
            if best is None or total < best[0]:
                best = (total, s)
        assert best is not None
        total, s = best
        change = "" if previous is None else f"{100 * (s['travel_time_s'] / previous - 1):+.3f}%"
        previous = s["travel_time_s"]
        print(f"{s['dx_m']:7.2f} {s['n_intervals']:5d} {s['n_variables']:6d} "
              f"{s['build_time_s']:8.3f} {s['solve_time_s']:8.3f} {total:8.3f} "
              f"{s['iterations']:5d} {s['status']:>8} {format_duration(s['travel_time_s']):>8} "
              f"{change:>8}")


if __name__ == "__main__":
    main()
