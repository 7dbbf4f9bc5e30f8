"""Benchmark: the e-bike classes on the bundled century, and what their limits cost.

For every class (``params.ebike``) the NLP's fastest ride: travel time, battery used, rider
work, where the motor helps (its energy by road grade, the distance assisted, the distance
ridden faster than the cut-off); every plan checked against its class's rules
(``assist_checks``). Then, for ``eu-pedelec``: the DP against the NLP, the effect of the
cut-off's smoothing (the taper width, which is also the NLP's smoothing), the plan ridden in
the simulator, and the target-time goal 10 % slower and 10 % faster than the fastest ride.

Writes ``docs/ebike.md`` and ``docs/ebike/classes.png`` (``--out`` another folder) and prints
the same tables. Run: ``python benchmarks/ebike_classes.py [--rider NAME]`` (the default
rider of every command unless ``--rider``; some 13 NLP solves of the century with the mesh
refinement and a DP at half the default speed spacing: about two hours on 2 cores; ``--quick``
writes the classes only, ``--pedelec-only`` the eu-pedelec sections only, into
``ebike-pedelec.md``: run side by side, the two files one after the other are the page).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from ebike_ocp.checks.assist import assist_report, max_violation_w
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.errors import InfeasibleError
from ebike_ocp.model import energy_capacity_j
from ebike_ocp.ocp import OcpResult, OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import EBIKE_CLASSES, Params, describe_ebike, with_ebike
from ebike_ocp.params.riders import DEFAULT_RIDER, load_rider
from ebike_ocp.plan.goal import RideGoal, rider_work_j
from ebike_ocp.plan.plan import Plan
from ebike_ocp.report import plot_plans, save_figure
from ebike_ocp.routes import DEFAULT_ROUTE, load_route
from ebike_ocp.sim import PlanFollower, simulate
from ebike_ocp.support.durations import format_duration

# the DP's speed spacing for the pedelec: half the default (benchmarks/ebike_dp_gap.py, session
# 6: +0.668 % of the NLP at 0.44 m/s, +0.467 % at 0.22 m/s with the trained-amateur rider)
DP_SETTINGS = DPSettings(dv_mps=0.22)
GRADE_BANDS = ((-1.0, 0.0, "descents"), (0.0, 0.03, "0-3 %"), (0.03, 0.06, "3-6 %"),
               (0.06, 1.0, "> 6 %"))


def where_motor_helps(plan: Plan, p: Params) -> dict[str, float]:
    """Motor energy at the wheel by grade band (% of the motor's), km assisted, km above
    the cut-off."""
    t = plan.table
    dt = np.diff(t["time_s"].to_numpy(float))
    pem = t["p_em_w"].to_numpy(float)[:-1]
    g = t["grade"].to_numpy(float)[:-1]
    dx = np.diff(t["distance_m"].to_numpy(float))
    e = np.maximum(pem, 0.0) * dt
    total = max(float(e.sum()), 1e-9)
    out = {name: 100.0 * float(e[(g >= lo) & (g < hi)].sum()) / total
           for lo, hi, name in GRADE_BANDS}
    out["assisted_km"] = float(dx[pem > 1.0].sum()) / 1000.0
    v = t["v_mps"].to_numpy(float)[:-1]
    cut = p.motor.assist_cutoff_kmh / 3.6
    out["above_cutoff_km"] = float(dx[v > cut].sum()) / 1000.0 if np.isfinite(cut) else 0.0
    return out


def reading(plans: dict[str, Plan], base: Params) -> str:
    """The class table in words, from its figures (the order, whose battery ran out)."""
    order = sorted(plans, key=lambda n: plans[n].travel_time_s)
    wh = {n: energy_capacity_j(with_ebike(base, n)) / 3600.0 for n in plans}
    empty = [n for n in order if plans[n].summary["final_soc"] < 0.01]
    text = ("Reading it: from the fastest to the slowest, "
            + ", ".join(f"`{n}` {format_duration(plans[n].travel_time_s)} ({wh[n]:.0f} Wh)"
                        for n in order) + ". ")
    if len(empty) == len(order):
        text += ("Every class empties its battery, so the battery's size sets much of the "
                 "order, before the motor's limits do. ")
    elif empty:
        text += (f"{', '.join(f'`{n}`' for n in empty)} empty their battery; a final SOC "
                 "above 0 is battery that the class's limits left unused. ")
    text += ("A cut-off decides where the motor's energy can go: the rider rides the km above "
             "the cut-off on his own, so the motor's energy goes to the climbs, where the bike "
             "is slow, and there the peak power and the assist ratio bound it (roughly: the lower "
             "the cut-off, the larger the share of the motor's energy on grades over 6 %).")
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs"))
    ap.add_argument("--quick", action="store_true",
                    help="the classes only: no DP, smoothing study, simulator ride or goals")
    ap.add_argument("--pedelec-only", action="store_true",
                    help="the eu-pedelec sections only (the DP, the simulator ride, the "
                         "smoothing, the goals), written to OUT/ebike-pedelec.md: run beside "
                         "--quick in a second process on a 2-core machine, then the page is "
                         "the two files one after the other")
    ap.add_argument("--rider", default=DEFAULT_RIDER,
                    help=f"rider preset or file (default {DEFAULT_RIDER}, the CLI's default)")
    args = ap.parse_args()
    spec = load_rider(args.rider)
    base = spec.apply(Params())  # the paper's bike and the chosen rider
    route = load_route(args.route)
    settings = OcpSettings()
    lines: list[str] = []

    def emit(text: str = "") -> None:
        print(text, flush=True)
        lines.append(text)

    t_start = time.perf_counter()
    if args.pedelec_only:
        _pedelec_sections(route, base, settings, emit,
                          solve_goal(route, with_ebike(base, "eu-pedelec"), settings, RideGoal()))
        emit()
        emit(f"(the eu-pedelec sections: {time.perf_counter() - t_start:.0f} s)")
        _write(Path(args.out), lines, "ebike-pedelec.md")
        return
    emit("# E-bike classes on the bundled century")
    emit()
    cmd = "python benchmarks/ebike_classes.py" + (
        f" --rider {args.rider}" if args.rider != DEFAULT_RIDER else "")
    emit(f"Regenerate with `{cmd}` (writes this page and `docs/ebike/classes.png`; about two "
         "hours on 2 cores, or `--quick` and `--pedelec-only` side by side in two processes, "
         "the page then being `ebike.md` followed by `ebike-pedelec.md`). Figures were "
         "measured on a shared 2-core machine; times are indicative. Only the motor and the "
         "battery differ from class to class; the rider is the same on every bike:")
    emit()
    emit(f"{spec.headline()} (`--rider {args.rider}`"
         + (", the default of every command)." if args.rider == DEFAULT_RIDER else ")."))
    emit()
    emit(f"Route {route.name}: {route.total_distance_m / 1000:.1f} km, "
         f"{route.climbing_m:.0f} m climbing; NLP dx {settings.dx_m:g} m, "
         f"degree {settings.degree}.")
    emit()
    emit("## The classes")
    emit()
    emit("Sources of every value: `ebike-ocp params --ebike NAME` (a TOML template with the "
         "source of each field) and `src/ebike_ocp/params/ebike.py`.")
    emit()
    for name in EBIKE_CLASSES:
        emit(f"- `{name}`: {EBIKE_CLASSES[name].description}.  \n  "
             f"{describe_ebike(with_ebike(base, name))}")
    emit()
    emit("## Fastest ride per class")
    emit()
    emit("| class | travel time | final SOC | battery used (Wh) | rider work (Wh) | IPOPT "
         "status, iterations (all mesh passes) | motor energy: descents / 0-3 % / 3-6 % / "
         "> 6 % | km assisted | km above the cut-off | rule violations (W) |")
    emit("|---|---|---|---|---|---|---|---|---|---|")
    plans: dict[str, Plan] = {}
    fastest: dict[str, OcpResult] = {}
    for name in EBIKE_CLASSES:
        p = with_ebike(base, name)
        t0 = time.perf_counter()
        fastest[name] = solve_goal(route, p, settings, RideGoal())
        plan = fastest[name].plan
        s = plan.summary
        w = where_motor_helps(plan, p)
        plans[name] = plan
        emit(f"| {name} | {format_duration(plan.travel_time_s)} | {s['final_soc']:.3f} | "
             f"{s['battery_used_wh']:.0f} | {s['rider_work_wh']:.0f} | {s['status']}, "
             f"{_iterations(s)} ({time.perf_counter() - t0:.0f} s) | "
             f"{w['descents']:.0f} / {w['0-3 %']:.0f} / {w['3-6 %']:.0f} / {w['> 6 %']:.0f} % | "
             f"{w['assisted_km']:.1f} | {w['above_cutoff_km']:.1f} | "
             f"{max_violation_w(assist_report(plan, p)):.2g} |")
    emit()
    emit("Battery used: the SOC drop times V_oc x capacity. Motor energy: the assist at the "
         "wheel, by the grade of the road where it is given. Rule violations: the largest "
         "excess over all rows of the class's rules (assist above the cut-off by 0.5 %, above "
         "the peak, above the assist ratio, without pedalling, regeneration on a drive that "
         "cannot), `ebike_ocp.checks.assist`.")
    emit()
    emit(reading(plans, base))
    out = Path(args.out)
    fig = plot_plans(list(plans.values()), list(plans),
                     title=f"{route.name}: the fastest ride of each e-bike class (NLP)")
    save_figure(fig, out / "ebike" / "classes.png")
    emit()
    emit("![the classes' fastest rides](ebike/classes.png)")
    if args.quick:
        _write(out, lines)
        return

    _pedelec_sections(route, base, settings, emit, fastest["eu-pedelec"])
    emit()
    emit(f"(all of the above: {time.perf_counter() - t_start:.0f} s)")
    _write(out, lines)


def _pedelec_sections(route, base: Params, settings: OcpSettings, emit,
                      fastest: OcpResult) -> None:
    """The eu-pedelec's DP against the NLP, its plan ridden in the simulator, the smoothing of
    the cut-off and the ride goals (``fastest``: its fastest ride, already solved)."""
    eu = with_ebike(base, "eu-pedelec")
    nlp = fastest.plan
    emit()
    emit("## eu-pedelec: the DP against the NLP")
    emit()
    t0 = time.perf_counter()
    dp = solve_route_dp(route, eu, DP_SETTINGS).plan
    rel = dp.travel_time_s / nlp.travel_time_s - 1.0
    emit(f"DP (speed spacing {DP_SETTINGS.dv_mps:g} m/s, half the default's: the cut-off's "
         f"taper is 2 km/h wide; `python benchmarks/ebike_dp_gap.py` compares spacings) "
         f"{format_duration(dp.travel_time_s)} vs NLP "
         f"{format_duration(nlp.travel_time_s)}: {100 * rel:+.2f} % "
         f"(DP {time.perf_counter() - t0:.0f} s); final SOC DP {dp.summary['final_soc']:.3f}, "
         f"NLP {nlp.summary['final_soc']:.3f}; DP rule violations "
         f"{max_violation_w(assist_report(dp, eu)) + 0.0:.2g} W.")
    emit()
    emit("## eu-pedelec: the plan ridden in the simulator")
    emit()
    sim = simulate(route, eu, PlanFollower(nlp)).plan
    r = assist_report(sim, eu)
    emit(f"Simulated ride of the NLP plan (real gears, dt 0.5 s): "
         f"{format_duration(sim.travel_time_s)}, final SOC {sim.summary['final_soc']:.3f}; "
         f"rule violations: " + ", ".join(f"{k} {v + 0.0:.2g}" for k, v in r.items()) + ".")
    emit()
    emit("## eu-pedelec: the smoothing of the cut-off")
    emit()
    emit("The NLP carries the cut-off as a fade of the motor's command, c(v) (a quintic "
         "smoothstep over the taper width below the cut-off, `model.assist`). The taper is both "
         "the physical fade and the NLP's smoothing; narrower is closer to a hard cut-off and "
         "harder for IPOPT. Every row on the first mesh alone (the terrain mesh of as many "
         "intervals as a 125 m mesh, x 1.5; no refinement, no secondary solve: the "
         "formulation's effect, not the mesh's; the refined fastest ride above is "
         f"{format_duration(nlp.travel_time_s)}):")
    emit()
    emit("| taper (km/h) | travel time | change vs 2 km/h | final SOC | IPOPT status | "
         "iterations | solve (s) |")
    emit("|---|---|---|---|---|---|---|")
    uniform = dataclasses.replace(settings, refine_rounds=0, measure_secondary_cost=False)
    base_t = None
    for taper in (2.0, 4.0, 1.0, 0.5, 0.25):
        p = eu.replace(motor={"assist_taper_kmh": taper})
        try:
            s = solve_goal(route, p, uniform, RideGoal()).plan.summary
            base_t = base_t or s["travel_time_s"]
            emit(f"| {taper:g} | {format_duration(s['travel_time_s'])} | "
                 f"{100 * (s['travel_time_s'] / base_t - 1):+.2f} % | {s['final_soc']:.3f} | "
                 f"{s['status']} | {_iterations(s)} | "
                 f"{s.get('solve_time_total_s', s['solve_time_s']):.1f} |")
        except InfeasibleError as exc:
            emit(f"| {taper:g} | - | - | - | failed: {exc} | - | - |")
    emit()
    emit("A hard cut-off written as a path constraint P_mot <= P_max c(v) instead (tried first) "
         "stalled IPOPT at its 1000-iteration limit: above the cut-off it is active together "
         "with P_mot >= 0 with opposite gradients.")
    emit()
    emit("## eu-pedelec: ride goals")
    emit()
    t_min = nlp.travel_time_s
    goal = RideGoal("target-time", target_time_s=1.1 * t_min)
    slow = solve_goal(route, eu, settings, goal, fastest=fastest).plan
    emit(f"- `--target-time {format_duration(1.1 * t_min)}` (10 % slower than the fastest "
         f"{format_duration(t_min)}): {format_duration(slow.travel_time_s)} "
         f"({100 * (slow.travel_time_s / goal.target_time_s - 1):+.3f} % of the target), "
         f"rider work {rider_work_j(slow.table) / 3600:.0f} Wh against "
         f"{rider_work_j(nlp.table) / 3600:.0f} Wh for the fastest ride, final SOC "
         f"{slow.summary['final_soc']:.3f}; IPOPT {slow.summary['status']}, "
         f"{_iterations(slow.summary)} iterations.")
    try:
        solve_goal(route, eu, settings, RideGoal("target-time", target_time_s=0.9 * t_min),
                   fastest=fastest)
        emit("- 10 % faster: unexpectedly solved")
    except InfeasibleError as exc:
        emit(f"- `--target-time {format_duration(0.9 * t_min)}` (10 % faster): exit 3, "
             f"\"{exc}\"")
    eff = solve_goal(route, eu, settings, RideGoal("effort", effort=0.8)).plan
    b = eff.summary["effort_bound"]
    ratio = b.get("mean_power_over_power_for_duration")
    emit(f"- `--effort 0.8` ({b['meaning']}): {format_duration(eff.travel_time_s)}, max SOF "
         f"{b['max_sof']:.3f} (fastest ride: {nlp.summary['max_sof']:.3f}), mean rider power "
         f"{b['mean_rider_power_w']:.0f} W"
         + (f" = {ratio:.3f} x the rider's power for that duration" if ratio else "")
         + f"; bound kept: {'yes' if b['ok'] else 'no'}.")


def _iterations(summary: dict) -> int:
    """IPOPT iterations of every pass of a solve (the mesh refinement's and the fixed point's),
    not only the last pass's."""
    return int(summary.get("iterations_total", summary["iterations"]))


def _write(out: Path, lines: list[str], name: str = "ebike.md") -> None:
    path = out / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {path}" + (f" and {out / 'ebike' / 'classes.png'}" if name == "ebike.md"
                              else ""))


if __name__ == "__main__":
    main()
