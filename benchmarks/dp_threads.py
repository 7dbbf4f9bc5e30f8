"""The DP's backward pass on the century alone, by the kernel's thread choice.

For each choice (``auto``: the DP's own, timed on whole stages; or a fixed count), runs the
backward pass of ``dp`` (the paper's rider and grid, or ``--rider NAME`` at the default grid)
``--runs`` times, alternating the choices, and prints per choice the median wall and CPU
time, the thread count most stages ran with, and the value at one state (the same for every
choice: the kernel's values do not depend on its threads). Peak memory is the process's.

Run: ``python benchmarks/dp_threads.py [auto 1 2] [--rider NAME] [--runs 3]`` (~30 s for the
paper's grid).
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import statistics
import time

import numpy as np

from ebike_ocp.cli.common import resolve_rider_params, resolve_route
from ebike_ocp.dp.grid import StateGrid
from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.dp.solve import _backward_store
from ebike_ocp.mesh import default_scheme, mesh_inputs

#: A plausible time reference for a rider with a long-ride decline (6 s a 50 m stage): the
#: backward pass reads CP(t) at it; its bands, not the plan, are what is timed here.
STAGE_S = 6.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("choices", nargs="*", default=["auto", "1"])
    ap.add_argument("--rider", default="paper")
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    route = resolve_route(None)
    params, _ = resolve_rider_params(None, args.rider)
    base = DPSettings(dsoc=0.024) if args.rider == "paper" else DPSettings()
    mesh = mesh_inputs(route, base.dx_m, params, default_scheme())
    grid = StateGrid.build(base, params)
    reference = (None if args.rider == "paper"
                 else np.cumsum(np.full(mesh.n_intervals, STAGE_S)))
    times: dict[str, list[tuple[float, float, int, float]]] = {c: [] for c in args.choices}
    for _ in range(args.runs):
        for choice in args.choices:
            settings = dataclasses.replace(
                base, threads=None if choice == "auto" else int(choice))
            t0, c0 = time.perf_counter(), time.process_time()
            store = _backward_store(mesh, grid, settings, params, lambda *a: None, reference)
            times[choice].append((time.perf_counter() - t0, time.process_time() - c0,
                                  store.solver.threads.most_used, float(store[0][5, 0, -1])))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"backward pass, century, rider {args.rider}, grid {grid.shape}, "
          f"{mesh.n_intervals} stages, {args.runs} runs each; peak {peak_mb:.0f} MB")
    print("| threads | wall (median) | CPU (median) | threads most used | value at (v5, 0, 1) s |")
    print("|---|---|---|---|---|")
    for choice, rows in times.items():
        wall = statistics.median(r[0] for r in rows)
        cpu = statistics.median(r[1] for r in rows)
        print(f"| {choice} | {wall:.2f} s | {cpu:.2f} s | {rows[-1][2]} | {rows[-1][3]:.4f} |")


if __name__ == "__main__":
    main()
