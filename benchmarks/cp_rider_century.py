"""The critical-power rider on the bundled century: the figures issue 12 asks to show.

Plans the century for a rider preset (default trained-amateur) with the NLP and the DP and
prints: travel time and mean speed (against the ride recorded on this route, unassisted), the
plan's mean-maximal power against the rider's power-duration curve at every duration from 10 s
to the ride's length, the rider's 4-hour / 1-hour power, and the DP-NLP gap.

    .venv/bin/python benchmarks/cp_rider_century.py [--rider trained-amateur] [--no-dp]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.dp.solve import solve_route_dp
from ebike_ocp.model.critical_power import power_duration_w
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.riders.mmp import duration_grid_s, mean_maximal_power_w
from ebike_ocp.routes import DEFAULT_ROUTE, load_route
from ebike_ocp.support.durations import format_duration

# The ride recorded on this route (shared/routes/c1_mt_tam_century_2014.gpx, unassisted, rider
# unknown): 152.2 km in 6:23 moving time, 23.8 km/h (gpxpy's moving time).
RECORDED_MOVING_S = 6.3917 * 3600.0
RECORDED_KM = 152.2


def mmp_check(plan, rider) -> dict[str, float]:
    t = plan.table
    d = duration_grid_s(float(t["time_s"].iloc[-1]), 10.0)
    mmp = mean_maximal_power_w(t["time_s"].to_numpy(), t["p_rider_w"].to_numpy(), d)
    pd = np.asarray(power_duration_w(d, rider), dtype=float)
    ratio = mmp / pd
    i = int(np.argmax(ratio))
    return {"max_ratio": float(ratio.max()), "at_s": float(d[i]), "min_ratio": float(ratio.min()),
            "n": int(d.size)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rider", default="trained-amateur")
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--no-dp", action="store_true")
    args = ap.parse_args()
    spec = load_rider(args.rider)
    if spec.cp is None:
        raise SystemExit("a critical-power rider is needed")
    p = spec.apply(Params())
    route = load_route(args.route)
    print(spec.headline())
    r = spec.cp
    p1, p4 = float(power_duration_w(3600.0, r)), float(power_duration_w(14400.0, r))
    print(f"power-duration: 1 h {p1:.0f} W, 4 h {p4:.0f} W, 4 h / 1 h = {p4 / p1:.3f}")

    t0 = time.perf_counter()
    nlp = solve_route(route, p, OcpSettings()).plan
    s = nlp.summary
    km = s["distance_m"] / 1000.0
    print(f"NLP: {s['status']}, {s['iterations']} iterations in the last pass, "
          f"{s['elapsed_time_reference']['passes']} passes (CP mismatch "
          f"{s['elapsed_time_reference']['max_cp_mismatch_w']:.3f} W), "
          f"{time.perf_counter() - t0:.0f} s wall (measured under load)")
    v = km / (nlp.travel_time_s / 3600.0)
    t = nlp.table
    mean_p = float(np.sum(t["p_rider_w"].to_numpy()[:-1] * np.diff(t["time_s"].to_numpy()))
                   / nlp.travel_time_s)
    print(f"  travel time {format_duration(nlp.travel_time_s)}, {v:.1f} km/h over {km:.1f} km "
          f"and {s['climbing_m']:.0f} m; mean rider power {mean_p:.0f} W "
          f"({mean_p / r.mass_kg:.2f} W/kg, {100 * mean_p / r.cp_w:.0f} % of CP); battery "
          f"energy {s['battery_used_wh']:.0f} Wh; final SOC {s['final_soc']:.3f}")
    rec_kmh = RECORDED_KM / RECORDED_MOVING_S * 3600.0
    print(f"  the recorded ride on this route (unassisted): "
          f"{format_duration(RECORDED_MOVING_S)} moving, {rec_kmh:.1f} km/h")
    m = mmp_check(nlp, r)
    print(f"  plan MMP / rider power-duration, {m['n']} durations 10 s .. ride: max "
          f"{m['max_ratio']:.4f} (at {m['at_s']:.0f} s), min {m['min_ratio']:.3f}")
    if args.no_dp:
        return
    t0 = time.perf_counter()
    dp = solve_route_dp(route, p, DPSettings()).plan
    ref = dp.summary["elapsed_time_reference"]
    gap = dp.travel_time_s / nlp.travel_time_s - 1.0
    print(f"DP: {format_duration(dp.travel_time_s)}, {ref['passes']} passes (CP mismatch "
          f"{ref['max_cp_mismatch_w']:.3f} W), {time.perf_counter() - t0:.0f} s wall; "
          f"DP - NLP = {100 * gap:+.3f} %")
    md = mmp_check(dp, r)
    print(f"  DP plan MMP / rider power-duration: max {md['max_ratio']:.4f} "
          f"(at {md['at_s']:.0f} s)")


if __name__ == "__main__":
    main()
