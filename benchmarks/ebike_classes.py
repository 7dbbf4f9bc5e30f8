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
refinement and a DP: well over 10 minutes on 2 cores, run it on an idle machine; ``--quick``
skips the DP, the smoothing study and the goals).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ebike_ocp.assist_checks import assist_report, max_violation_w
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.errors import InfeasibleError
from ebike_ocp.goals import RideGoal, rider_work_j
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.goals import solve_goal
from ebike_ocp.params import EBIKE_CLASSES, Params, describe_ebike, with_ebike
from ebike_ocp.params.riders import DEFAULT_RIDER, load_rider
from ebike_ocp.plan import Plan, format_duration
from ebike_ocp.report import plot_plans, save_figure
from ebike_ocp.routes import DEFAULT_ROUTE, load_route
from ebike_ocp.sim import PlanFollower, simulate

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default=DEFAULT_ROUTE)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs"))
    ap.add_argument("--quick", action="store_true")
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
    emit("# E-bike classes on the bundled century")
    emit()
    cmd = "python benchmarks/ebike_classes.py" + (
        f" --rider {args.rider}" if args.rider != DEFAULT_RIDER else "")
    emit(f"Regenerate with `{cmd}` (writes this page and `docs/ebike/classes.png`). Figures "
         "were measured on a shared 2-core machine; times are indicative. Only the motor and "
         "the battery differ from class to class; the rider is the same on every bike:")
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
         "status, iterations | motor energy: descents / 0-3 % / 3-6 % / > 6 % | km assisted "
         "| km above the cut-off | rule violations (W) |")
    emit("|---|---|---|---|---|---|---|---|---|---|")
    plans: dict[str, Plan] = {}
    for name in EBIKE_CLASSES:
        p = with_ebike(base, name)
        t0 = time.perf_counter()
        plan = solve_goal(route, p, settings, RideGoal()).plan
        s = plan.summary
        w = where_motor_helps(plan, p)
        plans[name] = plan
        emit(f"| {name} | {format_duration(plan.travel_time_s)} | {s['final_soc']:.3f} | "
             f"{s['battery_used_wh']:.0f} | {s['rider_work_wh']:.0f} | {s['status']}, "
             f"{s['iterations']} ({time.perf_counter() - t0:.0f} s) | "
             f"{w['descents']:.0f} / {w['0-3 %']:.0f} / {w['3-6 %']:.0f} / {w['> 6 %']:.0f} % | "
             f"{w['assisted_km']:.1f} | {w['above_cutoff_km']:.1f} | "
             f"{max_violation_w(assist_report(plan, p)):.2g} |")
    emit()
    emit("Battery used: the SOC drop times V_oc x capacity. Motor energy: the assist at the "
         "wheel, by the grade of the road where it is given. Rule violations: the largest "
         "excess over all rows of the class's rules (assist above the cut-off by 0.5 %, above "
         "the peak, above the assist ratio, without pedalling, regeneration on a drive that "
         "cannot), `ebike_ocp.assist_checks`.")
    emit()
    emit("Reading it: a class with a cut-off cannot help where the rider rides faster than "
         "the cut-off on his own (the km above the cut-off), so its motor's energy goes to "
         "the climbs, where the bike is slow, and there the peak power and the assist ratio "
         "bound it; a final SOC above 0 is battery that these limits left unused. The faster "
         "cut-offs (class 3, speed pedelec) get closest to the paper's unrestricted bike.")
    out = Path(args.out)
    fig = plot_plans(list(plans.values()), list(plans),
                     title=f"{route.name}: the fastest ride of each e-bike class (NLP)")
    save_figure(fig, out / "ebike" / "classes.png")
    emit()
    emit("![the classes' fastest rides](ebike/classes.png)")
    if args.quick:
        _write(out, lines)
        return

    eu = with_ebike(base, "eu-pedelec")
    nlp = plans["eu-pedelec"]
    emit()
    emit("## eu-pedelec: the DP against the NLP")
    emit()
    t0 = time.perf_counter()
    dp = solve_route_dp(route, eu, DPSettings()).plan
    rel = dp.travel_time_s / nlp.travel_time_s - 1.0
    emit(f"DP (default grid) {format_duration(dp.travel_time_s)} vs NLP "
         f"{format_duration(nlp.travel_time_s)}: {100 * rel:+.2f} % "
         f"(DP {time.perf_counter() - t0:.0f} s); final SOC DP {dp.summary['final_soc']:.3f}, "
         f"NLP {nlp.summary['final_soc']:.3f}; DP rule violations "
         f"{max_violation_w(assist_report(dp, eu)):.2g} W.")
    emit()
    emit("## eu-pedelec: the plan ridden in the simulator")
    emit()
    sim = simulate(route, eu, PlanFollower(nlp)).plan
    r = assist_report(sim, eu)
    emit(f"Simulated ride of the NLP plan (real gears, dt 0.5 s): "
         f"{format_duration(sim.travel_time_s)}, final SOC {sim.summary['final_soc']:.3f}; "
         f"rule violations: " + ", ".join(f"{k} {v:.2g}" for k, v in r.items()) + ".")
    emit()
    emit("## eu-pedelec: the smoothing of the cut-off")
    emit()
    emit("The NLP carries the cut-off as a fade of the motor's command, c(v) (a quintic "
         "smoothstep over the taper width below the cut-off, `model.assist`). The taper is both "
         "the physical fade and the NLP's smoothing; narrower is closer to a hard cut-off and "
         "harder for IPOPT:")
    emit()
    emit("| taper (km/h) | travel time | change vs 2 km/h | final SOC | IPOPT status | "
         "iterations | solve (s) |")
    emit("|---|---|---|---|---|---|---|")
    base_t = nlp.travel_time_s
    for taper in (4.0, 2.0, 1.0, 0.5, 0.25):
        p = eu.replace(motor={"assist_taper_kmh": taper})
        try:
            s = solve_goal(route, p, settings, RideGoal()).plan.summary
            emit(f"| {taper:g} | {format_duration(s['travel_time_s'])} | "
                 f"{100 * (s['travel_time_s'] / base_t - 1):+.2f} % | {s['final_soc']:.3f} | "
                 f"{s['status']} | {s['iterations']} | {s['solve_time_s']:.1f} |")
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
    slow = solve_goal(route, eu, settings, goal).plan
    emit(f"- `--target-time {format_duration(1.1 * t_min)}` (10 % slower than the fastest "
         f"{format_duration(t_min)}): {format_duration(slow.travel_time_s)} "
         f"({100 * (slow.travel_time_s / goal.target_time_s - 1):+.3f} % of the target), "
         f"rider work {rider_work_j(slow.table) / 3600:.0f} Wh against "
         f"{rider_work_j(nlp.table) / 3600:.0f} Wh for the fastest ride, final SOC "
         f"{slow.summary['final_soc']:.3f}; IPOPT {slow.summary['status']}, "
         f"{slow.summary['iterations']} iterations.")
    try:
        solve_goal(route, eu, settings, RideGoal("target-time", target_time_s=0.9 * t_min))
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
    emit()
    emit(f"(all of the above: {time.perf_counter() - t_start:.0f} s)")
    _write(out, lines)


def _write(out: Path, lines: list[str]) -> None:
    path = out / "ebike.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {path} and {out / 'ebike' / 'classes.png'}")


if __name__ == "__main__":
    main()
