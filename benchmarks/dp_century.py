"""Benchmark: the DP on the bundled century at the paper's grid (issue 3: <= 15 s, <= 1 GB).

Run in a fresh process:  python benchmarks/dp_century.py [ROUTE] [--repeat N]

Prints the backward / forward / total solve time, the peak resident memory of the process
(getrusage; it includes the interpreter and every library imported) and the DP's own traced
peak (tracemalloc over the backward pass), and the travel time. The first run after an
install compiles the numba kernel (cached under __pycache__ afterwards); the compile is done
once before timing.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("route", nargs="?", default="mt-tam-century")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()

    from ebike_ocp.dp import DPSettings, solve_route_dp
    from ebike_ocp.dp.kernel import backward_stage
    from ebike_ocp.params import Params
    from ebike_ocp.routes import load_route

    p = Params()
    route = load_route(args.route)
    # Warm the compiled kernel (loads it from numba's cache, or compiles it once).
    backward_stage(
        np.full((2, 2, 20), np.inf, np.float32), 1, np.zeros((2, 2)),
        -np.ones((2, 2, 1, 2), np.int32), np.zeros((2, 2, 1, 2), np.float32),
        np.full((2, 2, 1), np.inf), -np.ones((2, 2, 2), np.int32),
        np.zeros((2, 2, 2), np.float32), np.full((2, 2, 2), np.inf), np.zeros((2, 2), bool),
        np.zeros((2, 2, 16), np.float32),
    )
    print(f"route {route.name}: {route.distance_m[-1] / 1000:.1f} km, cores {os.cpu_count()}")
    for k in range(args.repeat):
        t0 = time.perf_counter()
        res = solve_route_dp(route, p, DPSettings())
        wall = time.perf_counter() - t0
        s = res.plan.summary
        g = s["grid"]
        print(
            f"run {k + 1}: grid {s['n_intervals']} x {g['n_v']} x {g['n_sof']} x {g['n_soc']}  "
            f"backward {s['backward_time_s']:.2f} s  forward {s['forward_time_s']:.2f} s  "
            f"solve {s['solve_time_s']:.2f} s (wall incl. mesh {wall:.2f} s)"
        )
        print(
            f"        travel time {s['travel_time_s']:.1f} s  value at start "
            f"{s['dp_value_s']:.1f} s  DP traced peak {s['dp_traced_peak_mb']:.0f} MB  "
            f"kernel threads {s['kernel_threads']}"
        )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak resident memory of the process {peak:.0f} MB")


if __name__ == "__main__":
    main()
