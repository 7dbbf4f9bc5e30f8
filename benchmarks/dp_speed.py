"""Benchmark: the DP's figures (issues 20 and 22): median of N runs, wall and CPU, peak memory.

Run:  python benchmarks/dp_speed.py [ROUTE ...] [--rider NAME] [--grid default|paper]
                                    [--repeat 3] [--check] [--set key=value ...]

Each run is a fresh process (its peak resident memory is its own: getrusage of the child,
interpreter and libraries included), after one warm-up process that loads (or compiles) the
numba kernel, so the figures are "warm". Reported per run: the solve's wall time (backward,
forward), the process's CPU time (every thread), peak memory, the travel time.

``--grid paper`` is the paper's grid (dV 0.44 m/s, dSOF 0.042, dSOC 0.024) on the DP's
default 50 m stages; ``default`` is ``DPSettings()`` (dSOC 0.012). ``--set dx_m=125`` etc.
change any other setting.

``--check`` also writes the last run's plan.csv and reads it back, and prints what issue 22
asks of it: the plan's controls ridden open loop on the route at 1 m steps without the
limiter (peak speed against the cap; also restarted at every row, which keeps one row's
small defect out of the next), rows of zero length (repeated distances in plan.csv), and the
plan.csv invariants (time increasing, SOC and SOF in range).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

GRIDS = {
    "default": {},
    "paper": {"dsoc": 0.024},
}


def _child(spec: dict) -> dict:
    import resource
    import time

    import numpy as np

    from ebike_ocp.dp import DPSettings, solve_route_dp
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import load_rider
    from ebike_ocp.routes import load_route

    params = load_rider(spec["rider"]).apply(Params())
    route = load_route(spec["route"])
    settings = DPSettings(**spec["settings"])
    c0, t0 = time.process_time(), time.perf_counter()
    res = solve_route_dp(route, params, settings)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    s = res.plan.summary
    out = {
        "wall_s": wall, "cpu_s": cpu,
        "solve_s": s["solve_time_s"], "backward_s": s["backward_time_s"],
        "forward_s": s["forward_time_s"],
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "estimate_mb": s["memory_estimate_mb"], "travel_time_s": s["travel_time_s"],
        "grid": s["grid"], "n_intervals": s["n_intervals"], "n_rows": s["n_rows"],
        "limiter_brake_energy_wh": s["limiter_brake_energy_wh"],
    }
    if spec.get("check"):
        from ebike_ocp.checks.reintegration import along_road_check
        from ebike_ocp.plan.plan import Plan

        with tempfile.TemporaryDirectory() as d:
            res.plan.write(d)
            plan = Plan.read(d)
        t = plan.table
        x = t["distance_m"].to_numpy(float)
        cap = params.limits.v_max_mps
        rides = {}
        for name, restart in (("open_loop", False), ("restarted", True)):
            chk = along_road_check(plan, params, route, step_m=1.0, limiter=False,
                                   restart=restart)
            rides[name] = {"max_v_mps": chk.max_v_mps,
                           "over_cap_pct": 100.0 * (chk.max_v_mps / cap - 1.0)}
        out["check"] = {
            "v_max_mps": cap,
            "rides_1m": rides,
            "repeated_distances": int(np.sum(np.diff(x) <= 0.0)),
            "time_not_increasing": int(np.sum(np.diff(t["time_s"].to_numpy(float)) <= 0.0)),
            "soc_out_of_range": int(np.sum((t["soc"] < 0) | (t["soc"] > 1))),
            "sof_out_of_range": int(np.sum((t["sof"] < 0) | (t["sof"] > 1))),
        }
    return out


def _run(spec: dict) -> dict:
    proc = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)],
                          capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"run failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _value(text: str) -> object:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("routes", nargs="*", default=["mt-tam-century"])
    ap.add_argument("--rider", default=None, help="rider preset (default: the CLI's default)")
    ap.add_argument("--grid", choices=sorted(GRIDS), default="default")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a DPSettings field, e.g. dx_m=125 (repeatable)")
    ap.add_argument("--json", type=Path, help="also write every run's figures here")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(_child(json.loads(args.child))))
        return

    settings: dict[str, object] = dict(GRIDS[args.grid])
    for kv in args.set:
        k, _, v = kv.partition("=")
        settings[k] = _value(v)
    results = []
    # warm-up: the numba kernel loaded from its cache (or compiled) once, a short route
    _run({"route": "mt-tam-climb", "rider": args.rider, "settings": {**settings, "dx_m": 500.0}})
    print(f"rider {args.rider or '(default)'}, grid {args.grid}, settings {settings}, "
          f"median of {args.repeat} fresh processes (warm)")
    header = ("route", "stages", "grid", "wall s", "CPU s", "backward s", "forward s",
              "peak MB", "travel s")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for route in args.routes:
        runs = []
        for k in range(args.repeat):
            spec = {"route": route, "rider": args.rider, "settings": settings,
                    "check": args.check and k == args.repeat - 1}
            runs.append(_run(spec))
        med = {key: statistics.median(r[key] for r in runs)
               for key in ("wall_s", "cpu_s", "backward_s", "forward_s", "peak_mb")}
        g = runs[-1]["grid"]
        print(f"| {route} | {runs[-1]['n_intervals']} | {g['n_v']} x {g['n_sof']} x "
              f"{g['n_soc']} | {med['wall_s']:.2f} | {med['cpu_s']:.2f} | "
              f"{med['backward_s']:.2f} | {med['forward_s']:.2f} | {med['peak_mb']:.0f} | "
              f"{runs[-1]['travel_time_s']:.1f} |")
        results.append({"route": route, "runs": runs, "median": med})
    for r in results:
        chk = r["runs"][-1].get("check")
        if chk:
            print(f"{r['route']}: " + json.dumps(chk))
    if args.json:
        args.json.write_text(json.dumps({"rider": args.rider, "grid": args.grid,
                                         "settings": settings, "results": results}, indent=1))


if __name__ == "__main__":
    main()
