"""Benchmark: why the open-loop audit of a 25 km/h bike's century plan diverges, and the
restarted audit that does not (docs/model.md, "Constraints along the road").

For each bike: solves the route (dx 125 m, refined), then audits the plan on the 10 m road
twice: open loop (``checks.along_road_check``: every interval from where the previous one's
ride ended) and restarted (``restart=True``: every interval from the plan's state at its
start). Prints for both the fastest speed, the largest speed error at a row and the time
against the plan's; for the open loop where its error first passes 0.01 / 0.1 / 1 m/s and
the controls there. Then the stability of the held controls along the plan: the growth rate
of a speed perturbation, d(dv/dx)/dv (1/m, finite differences of the model's rates), how
many intervals have it positive and how many of those regenerate, and the largest
amplification exp(integral of the rate) over a stretch.

Run: ``python benchmarks/open_loop_stability.py [--route NAME] [--dx 125] [--paper]``
(``--paper``: also the paper's bike, for comparison).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from ebike_ocp.checks.reintegration import along_road_check
from ebike_ocp.mesh import Road
from ebike_ocp.model import rider_model, smooth_cadence_radps
from ebike_ocp.model.integrate import distance_rates, rk4_distance_step
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.routes import DEFAULT_ROUTE, load_route

EU_BIKE = {"limits": {"v_max_mps": 25.0 / 3.6}, "motor": {"p_motoring_max_w": 250.0}}


def _open_loop_speeds(plan, p: Params, road: Road) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The open-loop ride's speed at each row (as checks.integrate_plan rides it), stopping
    where it stalls or diverges."""
    t = plan.table
    x = t["distance_m"].to_numpy(float)
    pr, pem, fb = (t[c].to_numpy(float) for c in ("p_rider_w", "p_em_w", "brake_n"))
    rider = rider_model(p)
    y = np.array([0.0, t["v_mps"].iloc[0], t["sof"].iloc[0], t["soc"].iloc[0]])
    out = [y[1]]
    with np.errstate(all="ignore"):
        for i in range(len(x) - 1):
            n = max(1, int(np.ceil((x[i + 1] - x[i]) / 2.0 - 1e-9)))
            h = (x[i + 1] - x[i]) / n
            g, w = road.at(x[i] + (np.arange(n) + 0.5) * h)
            for k in range(n):
                y = rk4_distance_step(y, h, pr[i], pem[i], fb[i], g[k], w[k],
                                      smooth_cadence_radps, p, rider)
            out.append(y[1])
            if not np.isfinite(y[1]) or y[1] < 0.5:
                break
    return np.array(out)


def _growth(plan, p: Params, road: Road) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """d(dv/dx)/dv (1/m) at each interval's start under its held controls, and the lengths."""
    t = plan.table
    x = t["distance_m"].to_numpy(float)
    y = np.vstack([t[c].to_numpy(float)[:-1] for c in ("time_s", "v_mps", "sof", "soc")])
    pr, pem, fb = (t[c].to_numpy(float)[:-1] for c in ("p_rider_w", "p_em_w", "brake_n"))
    g, w = road.at(0.5 * (x[:-1] + x[1:]))
    dv = np.array([[0.0], [1e-4], [0.0], [0.0]])
    rider = rider_model(p)

    def rate(yy: np.ndarray) -> np.ndarray:
        return distance_rates(yy, pr, pem, fb, g, w, smooth_cadence_radps, p, rider)[1]

    return (rate(y + dv) - rate(y - dv)) / 2e-4, np.diff(x)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--dx", type=float, default=125.0)
    ap.add_argument("--paper", action="store_true")
    args = ap.parse_args()
    route = load_route(args.route)
    road = Road.from_route(route, Params(), 10.0)
    bikes = [("25 km/h 250 W", Params().replace(**EU_BIKE))]
    bikes += [("paper", Params())] if args.paper else []
    for name, p in bikes:
        t0 = time.perf_counter()
        plan = solve_route(route, p, OcpSettings(dx_m=args.dx)).plan
        s = plan.summary
        print(f"{route.name} [{name}]: {s['n_intervals']} intervals, travel "
              f"{plan.travel_time_s:.1f} s, solved in {time.perf_counter() - t0:.0f} s wall "
              f"(load {os.getloadavg()[0]:.1f})")
        vmax = p.limits.v_max_mps
        for label, restart in (("open loop", False), ("restarted", True)):
            chk = along_road_check(plan, p, route, restart=restart)
            excess = 100 * (chk.max_v_mps / vmax - 1)
            print(f"  {label:>9}: v max {chk.max_v_mps:.3f} m/s ({excess:+.2f} "
                  f"% of v_max), largest speed error at a row {chk.max_abs_v_error_mps:.3g} m/s, "
                  f"ride {chk.travel_time_s:.1f} s vs plan {plan.travel_time_s:.1f} s "
                  f"({100 * chk.travel_time_rel_error:.3g} %), min v {chk.min_v_mps:.2f} m/s")
        v_plan = plan.column("v_mps")
        v_open = _open_loop_speeds(plan, p, road)
        err = np.abs(v_open - v_plan[: len(v_open)])
        x = plan.column("distance_m")
        for th in (0.01, 0.1, 1.0):
            if np.any(err > th):
                i = int(np.argmax(err > th))
                print(f"  open loop off by > {th:g} m/s from km {x[i] / 1000:.2f}: plan "
                      f"{v_plan[i]:.2f} m/s, ride {v_open[i]:.2f} m/s, motor "
                      f"{plan.column('p_em_w')[i - 1]:.0f} W, rider "
                      f"{plan.column('p_rider_w')[i - 1]:.0f} W, grade "
                      f"{100 * plan.column('grade')[i - 1]:.1f} %")
        lam, h = _growth(plan, p, road)
        regen = plan.column("p_em_w")[:-1] < -5.0
        acc = best = 0.0
        end = 0
        for i in range(len(lam)):
            acc = max(0.0, acc + lam[i] * h[i])
            if acc > best:
                best, end = acc, i
        print(f"  growth rate of a speed error: max {lam.max():.2e} 1/m; positive in "
              f"{int(np.sum(lam > 0))} of {len(lam)} intervals ({int(np.sum((lam > 0) & regen))} "
              f"of them regenerating); largest amplification over a stretch "
              f"exp({best:.1f}) = {np.exp(best):.3g}, ending at km {x[end + 1] / 1000:.1f}")


if __name__ == "__main__":
    main()
