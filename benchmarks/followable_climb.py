"""A plan a rider can follow (issue 23, item 5): rider-power jumps on mt-tam-climb (20 km,
810 m up) before and after the step limit, and what it costs in time.

For the paper's bike and the EU pedelec, the NLP's fastest plan without limits and with
``limits.rider_step_max_w = 50`` and ``limits.climb_min_power_w = 50`` (the parameter file
``[limits]`` table): jumps of more than 50 W between neighbouring rows of steady grade (a
change under 1 point), rows where rider and motor both coast on a climb (over 2 %), the largest
such jump, and the travel time. Writes ``docs/followable/rider-power-mt-tam-climb.png``
(``--out`` another folder) and prints the table in docs/followable.md. Run:
``python benchmarks/followable_climb.py`` (four NLP solves of the climb, two DP solves and four
simulated rides: a few minutes).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ebike_ocp.metrics.followable import rider_power_steps
from ebike_ocp.ocp import solve_route
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import DEFAULT_RIDER, load_rider
from ebike_ocp.report import save_figure
from ebike_ocp.routes import load_route
from ebike_ocp.sim import simulate_strategy
from ebike_ocp.support.durations import format_duration

ROUTE = "mt-tam-climb"
LIMITS = {"rider_step_max_w": 50.0, "climb_min_power_w": 50.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs/followable"))
    args = ap.parse_args()
    route = load_route(ROUTE)
    base = load_rider(DEFAULT_RIDER).apply(Params())
    print("| bike | plan | travel time | jumps > 50 W (steady grade) | largest such jump W "
          "| rows coasting on a climb | cost s |")
    print("|---|---|---|---|---|---|---|")
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for ax, bike in zip(axes, ("paper", "eu-pedelec"), strict=True):
        p = with_ebike(base, bike)
        t_free = None
        for label, q in (("fastest", p), ("limited", p.replace(limits=LIMITS))):
            res = solve_route(route, q)
            t = res.plan.table
            st = rider_power_steps(t, "nlp", q.limits.__dict__)
            time_s = float(res.plan.summary["travel_time_s"])
            t_free = time_s if t_free is None else t_free
            print(f"| {bike} | {label} | {format_duration(time_s)} ({time_s:.1f} s) | "
                  f"{st['jumps_over_step']} | {st['largest_steady_grade_jump_w']:.0f} | "
                  f"{st['zero_rows_on_climbs']} | {time_s - t_free:+.1f} |")
            x = t["distance_m"].to_numpy()[:-1] / 1000
            ax.step(x, t["p_rider_w"].to_numpy()[:-1], where="post", lw=0.9,
                    label=f"{label} ({st['jumps_over_step']} jumps > 50 W)")
        ax.set_ylabel(f"{bike}: rider power W")
        ax.legend(fontsize=8)
        twin = ax.twinx()
        twin.plot(route.distance_m / 1000, route.elevation_m, color="0.7", lw=0.8)
        twin.set_ylabel("elevation m", color="0.5")
    # the other methods, the paper's bike: the DP (its forward pass chooses among candidates)
    # and the simulator (its rider's steps rate-limited), without and with the limits
    from ebike_ocp.dp import solve_route_dp

    print()
    print("| method (paper's bike) | plan | travel time | jumps > 50 W (steady grade) | "
          "largest such jump W | rows coasting on a climb | cost s |")
    print("|---|---|---|---|---|---|---|")
    p = with_ebike(base, "paper")
    runs = (("dp", lambda q: solve_route_dp(route, q).plan),
            ("sim: aggressive", lambda q: simulate_strategy(route, q, "aggressive").plan),
            ("sim: conservative", lambda q: simulate_strategy(route, q, "conservative").plan))
    for name, run in runs:
        t_free = None
        for label, q in (("fastest", p), ("limited", p.replace(limits=LIMITS))):
            plan = run(q)
            st = rider_power_steps(plan.table, name, q.limits.__dict__)
            time_s = float(plan.summary["travel_time_s"])
            t_free = time_s if t_free is None else t_free
            print(f"| {name} | {label} | {format_duration(time_s)} ({time_s:.1f} s) | "
                  f"{st['jumps_over_step']} | {st['largest_steady_grade_jump_w']:.0f} | "
                  f"{st['zero_rows_on_climbs']} | {time_s - t_free:+.1f} |")
    axes[-1].set_xlabel("distance km")
    fig.suptitle(f"Rider power on {ROUTE}: the fastest plan and the step-limited one")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    print("wrote", save_figure(fig, args.out / "rider-power-mt-tam-climb.png"))


if __name__ == "__main__":
    main()
