"""The motor's heat on a long climb (issue 23, item 4): the EU pedelec on mt-tam-climb (20 km,
810 m up), the NLP with the motor's temperature as a state against the NLP without it, and each
plan ridden in the simulator (which always rides the heat: the drive derates as it would).

"Without the heat" is the same bike with its rating at its peak (570 W): the NLP then has no
T_m (``model.motor_thermal.heat_can_bind``), exactly the plan of the method before the state
existed; its temperature is evaluated on its motor power with the real 250 W rating.

Writes ``docs/ebike/motor-heat-mt-tam-climb.png`` (``--out`` another folder) and prints the
table in docs/ebike.md, "The motor's heat". Run: ``python benchmarks/motor_heat_climb.py``
(two NLP solves of the climb and two simulated rides: about a minute on 2 cores).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ebike_ocp.model.motor_thermal import temperature_series_c, thermal_of
from ebike_ocp.ocp import solve_route
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import DEFAULT_RIDER, load_rider
from ebike_ocp.report import save_figure
from ebike_ocp.routes import load_route
from ebike_ocp.sim import PlanFollower, simulate
from ebike_ocp.support.durations import format_duration

ROUTE = "mt-tam-climb"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs/ebike"))
    args = ap.parse_args()
    route = load_route(ROUTE)
    p = with_ebike(load_rider(DEFAULT_RIDER).apply(Params()), "eu-pedelec")
    th = thermal_of(p.motor)
    free = p.replace(motor={"p_rated_w": p.motor.p_motoring_max_w})  # no thermal limit
    rows = []
    traces = {}
    for label, q in (("with the heat (T_m a state)", p), ("without the heat", free)):
        res = solve_route(route, q)
        t = res.plan.table
        if "motor_temp_c" in t:
            temp = t["motor_temp_c"].to_numpy()
        else:  # evaluated on the plan with the real rating (what the drive would see)
            temp = temperature_series_c(t["time_s"].to_numpy(), t["p_em_w"].to_numpy(),
                                        p.motor.p_rated_w, th)
        # ridden: the simulator always rides the real motor's heat and derate
        ride = simulate(route, p, PlanFollower(res.plan)).plan
        rt = ride.table
        traces[label] = (t["distance_m"].to_numpy(), temp, t["p_em_w"].to_numpy(),
                         rt["distance_m"].to_numpy(), rt["motor_temp_c"].to_numpy())
        dt = np.diff(t["time_s"].to_numpy())
        rows.append((label, float(t["time_s"].iloc[-1]), float(temp.max()),
                     float(np.sum(dt[temp[:-1] > th.derate_start_c + 1e-6])) / 60.0,
                     float(res.plan.summary["battery_used_wh"]),
                     float(ride.summary["travel_time_s"]), float(rt["motor_temp_c"].max()),
                     int(ride.summary["counters"]["motor_derated_steps"])))
    print("| plan | NLP time | T_m max °C | min above 75 °C | battery Wh | ridden time "
          "| ridden T_m max °C | derated steps |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {format_duration(r[1])} ({r[1]:.1f} s) | {r[2]:.1f} | {r[3]:.1f} | "
              f"{r[4]:.0f} | {format_duration(r[5])} ({r[5]:.1f} s) | {r[6]:.1f} | {r[7]} |")
    cost = rows[0][1] - rows[1][1]
    print(f"the thermal limit costs {cost:.1f} s in the NLP's plan "
          f"({100 * cost / rows[1][1]:+.2f} %); ridden, the plan that ignores the heat takes "
          f"{rows[1][5] - rows[0][5]:+.1f} s against the heat-aware plan's ride")

    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    elev = route.elevation_at(traces["without the heat"][0])
    ax[0].plot(traces["without the heat"][0] / 1000, elev, color="0.4")
    ax[0].set_ylabel("elevation m")
    for (label, (x, temp, pem, xr, tr)), c in zip(traces.items(), ("C3", "C0"), strict=True):
        ax[1].plot(x / 1000, pem, color=c, lw=1, label=label)
        ax[2].plot(x / 1000, temp, color=c, lw=1.4, label=f"{label}: plan")
        ax[2].plot(xr / 1000, tr, color=c, lw=0.8, ls="--", label=f"{label}: ridden")
    ax[1].axhline(p.motor.p_rated_w, color="0.5", ls=":", lw=1)
    ax[1].set_ylabel("motor power W")
    ax[1].legend(fontsize=8)
    for y, name in ((th.derate_start_c, "derate"), (th.cutoff_c, "cut-off")):
        ax[2].axhline(y, color="0.5", ls=":", lw=1)
        ax[2].text(0.2, y + 0.5, name, fontsize=8, color="0.4")
    ax[2].set_ylabel("motor temperature °C")
    ax[2].set_xlabel("distance km")
    ax[2].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"EU pedelec (250 W rated, 570 W peak) on {ROUTE}, trained amateur")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    print("wrote", save_figure(fig, args.out / "motor-heat-mt-tam-climb.png"))


if __name__ == "__main__":
    main()
