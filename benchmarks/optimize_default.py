"""Benchmark: the README's first command, ``ebike-ocp optimize`` with every default (the
bundled century, the default rider and bike, dx 125 m refined where the ride shows a defect).

Prints the machine's load average before and after (2 cores shared: wall time depends on it,
CPU time much less), the wall and CPU time of each phase (solve with mesh refinement, the
rider summary, writing plan.csv/summary.json/plan.png), the peak resident memory, and per
solve: intervals, how it started (initial guess, primal or primal-dual warm), IPOPT
iterations, build and solve time, travel time and the defects the refinement found; then the
totals and the along-road audit of issue 10 (speed along the 10 m road against v_max, the
reported time against the re-integration, intervals assisting while braking).

Run: ``python benchmarks/optimize_default.py [--repeat N] [--route NAME] [--rider NAME]``.
To compare with another checkout, run the same script against its sources, back to back:
``PYTHONPATH=/path/to/other/src .venv/bin/python benchmarks/optimize_default.py``.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time

from ebike_ocp.checks.reintegration import along_road_check
from ebike_ocp.cli.common import attach_rider, resolve_rider_params
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.plan.goal import RideGoal
from ebike_ocp.report.plan_files import write_plan_outputs
from ebike_ocp.routes import DEFAULT_ROUTE, load_route


def _load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def _timed(fn):  # type: ignore[no-untyped-def]
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--rider", default=None, help="rider preset (default: the CLI's)")
    ap.add_argument("--dx", type=float, default=125.0)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()

    import ebike_ocp

    print(f"ebike_ocp from {os.path.dirname(ebike_ocp.__file__)}; {os.cpu_count()} cores")
    route = load_route(args.route)
    params, spec = resolve_rider_params(None, args.rider)
    # as `ebike-ocp optimize` sets it (its --max-memory-mb default, where the option exists)
    try:
        settings = OcpSettings(dx_m=args.dx, degree=2, max_memory_mb=2048.0)  # type: ignore[call-arg]
    except TypeError:
        settings = OcpSettings(dx_m=args.dx, degree=2)
    for run in range(1, args.repeat + 1):
        print(f"run {run}: load average before {_load()} (1/5/15 min)")
        result, wall, cpu = _timed(lambda: solve_goal(route, params, settings, RideGoal()))
        plan, s = result.plan, result.plan.summary
        _, wall_rider, _ = _timed(
            lambda: attach_rider(s, spec, params, s["travel_time_s"]))  # noqa: B023
        with tempfile.TemporaryDirectory() as tmp:
            _, wall_out, cpu_out = _timed(
                lambda: write_plan_outputs(plan, tmp, route=route))  # noqa: B023
        print(f"{'solve':>5} {'N':>6} {'start':>13} {'iter':>5} {'build_s':>8} {'solve_s':>8} "
              f"{'travel_s':>11} {'over':>5} {'off':>5} {'fight':>5}")
        for k, r in enumerate(s["mesh_refinement"], 1):
            print(f"{k:5d} {r['n_intervals']:6d} {r.get('warm_start', '?'):>13} "
                  f"{r['iterations']:5d} {r.get('build_time_s', float('nan')):8.2f} "
                  f"{r.get('solve_time_s', float('nan')):8.2f} {r['travel_time_s']:11.3f} "
                  f"{r['intervals_over_v_max']:5d} {r['intervals_off_speed']:5d} "
                  f"{r['intervals_assist_while_braking']:5d}")
        sec = s.get("secondary_criterion", {})
        ref = s.get("elapsed_time_reference")
        n_solves = len(s["mesh_refinement"]) + (1 if "time_alone_travel_time_s" in sec else 0)
        print(f"solve_route: {wall:.1f} s wall, {cpu:.1f} s CPU; {n_solves} IPOPT solves "
              f"(incl. the secondary criterion's cost), {s.get('iterations_total')} iterations "
              f"reported in total; "
              + (f"elapsed-time fixed point {ref['passes']} passes, CP mismatch "
                 f"{ref['max_cp_mismatch_w']:.4f} W; " if ref else "")
              + f"secondary criterion costs {sec.get('time_cost_s', float('nan')):.4f} s")
        print(f"rider summary {wall_rider:.1f} s wall; outputs (csv, json, png) {wall_out:.1f} s "
              f"wall, {cpu_out:.1f} s CPU; peak RSS "
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
        print(f"travel time {s['travel_time_s']:.3f} s; intervals {s['n_intervals']} "
              f"(from {s['mesh_refinement'][0]['n_intervals']}); load average after {_load()}")
        chk = along_road_check(plan, params, route)
        vmax = params.limits.v_max_mps
        print(f"along the 10 m road: v max {chk.max_v_mps:.3f} m/s "
              f"({100 * (chk.max_v_mps / vmax - 1):+.3f} % of v_max); reported vs ride "
              f"{100 * (plan.travel_time_s / chk.travel_time_s - 1):+.4f} %; assist > 5 W with "
              f"brake > 5 N: {s['assist_while_braking_intervals']} intervals")


if __name__ == "__main__":
    main()
