"""``ebike-ocp mpc``: ride a route with the shrinking-horizon MPC under a disturbance scenario."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import (
    attach_rider,
    check_speed_floor,
    echo_inputs,
    echo_written,
    heat_line,
    steps_line,
)
from ebike_ocp.cli.feedback import progress_bar, set_quiet
from ebike_ocp.cli.groups import option_groups
from ebike_ocp.cli.guards import check_output_folder
from ebike_ocp.cli.options import (
    DtOption,
    ForceOption,
    OutOption,
    QuietOption,
    RideInputs,
    StartOption,
    WindOption,
)
from ebike_ocp.cli.plan_run import RideDay
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import result_set
from ebike_ocp.io.provenance import provenance
from ebike_ocp.ocp.budget import check_nlp_budget

# mpc's own options
_Scenario = Annotated[str, typer.Option(
    "--scenario", help="Disturbance: none, rider-weak, rider-strong, rider-mvc-low, power-bias, "
                       "headwind, tailwind, gusty, battery-aged, or a TOML file.")]
_ReplanEvery = Annotated[float, typer.Option(
    "--replan-every", help="Re-plan spacing, m.")]
_Dx = Annotated[float, typer.Option(
    "--dx", help="The MPC's mesh step, m.")]
_Budget = Annotated[int, typer.Option(
    "--budget", help="Budget of one re-plan in IPOPT iterations (not seconds: the same scenario "
                     "gives the same ride on any machine).")]
_Drivetrain = Annotated[str, typer.Option(
    "--drivetrain", help="Plant drivetrain: gears|smooth.")]
_Compare = Annotated[bool, typer.Option(
    "--compare", help="Also ride the open-loop first plan, the DP table and the rule-based "
                      "strategies.")]
_NoDp = Annotated[bool, typer.Option(
    "--no-dp", help="With --compare: leave the DP table out.")]
_EstimateWind = Annotated[bool, typer.Option(
    "--estimate-wind/--no-estimate-wind", help="Estimate the headwind from the power balance and "
                                               "plan with it (experimental: faster rides in wind, "
                                               "slower re-plans under a tailwind).")]
_Identify = Annotated[bool, typer.Option(
    "--identify/--no-identify", help="Identify the rider's k, R, MVC on the road and plan for him "
                                     "(--no-identify: the paper's SOF estimator with the nominal "
                                     "rider only).")]


@app.command()
@option_groups
def mpc(
    *,
    scenario: _Scenario = "none",
    replan_every: _ReplanEvery = 1000.0,
    dx: _Dx = 125.0,
    budget: _Budget = 80,
    inputs: RideInputs,
    drivetrain: _Drivetrain = "gears",
    dt: DtOption = 0.5,
    compare: _Compare = False,
    no_dp: _NoDp = False,
    estimate_wind: _EstimateWind = False,
    identify: _Identify = True,
    start: StartOption = None,
    wind: WindOption = None,
    out: OutOption = Path("out"),
    force: ForceOption = False,
    quiet: QuietOption = False,
) -> None:
    """Closed-loop MPC ride; write plan.csv (trace), summary.json, replans.csv and figures."""
    set_quiet(quiet)
    from ebike_ocp.plan.goal import RideGoal

    check_output_folder(out, "mpc", force=force)
    with result_set(out, command="mpc") as rs:
        params, rider_spec = inputs.params_and_rider()
        day = RideDay.read(inputs.load_route(), params, start, wind, None, speed_floor=False)
        rte = day.route
        if day.forecast is not None and compare:
            raise InputError("--wind goes with the MPC's own ride, not yet with --compare")
        # the controller (CasADi) once the route and the parameters are read
        from ebike_ocp.mpc import MpcConfig, load_scenario
        from ebike_ocp.sim import SimSettings

        cfg = MpcConfig(dx_m=dx, replan_every_m=replan_every, max_iter=budget,
                        identify_rider=identify, estimate_wind=estimate_wind)
        settings = SimSettings(dt_s=dt, drivetrain=drivetrain)
        sc = load_scenario(scenario)
        check_speed_floor(rte, params)
        _check_spacing(rte, replan_every, dx)
        length_km = rte.total_distance_m / 1000.0
        goal = RideGoal()  # the MPC re-plans the fastest ride from where the rider is
        echo_inputs(params, goal, rider_spec)
        typer.echo(f"{rte.name}: {length_km:.1f} km, {rte.climbing_m:.0f} m climbing; "
                   f"scenario {sc.name}: {sc.description}")
        run, comp, day_lines, paths = _ride(day, params, rider_spec, goal, sc, cfg, settings,
                                            compare=compare, no_dp=no_dp, out_dir=rs.dir)
    from ebike_ocp.cli.ride_day import echo_ride_day

    _echo_run(run.summary)
    echo_ride_day(day_lines)
    if compare:
        _echo_comparison(comp)
    typer.echo(echo_written([rs.final(p) for p in paths.values()]))


def _ride(day: RideDay, params: Any, rider_spec: Any, goal: Any, sc: Any, cfg: Any,
          settings: Any, *, compare: bool, no_dp: bool, out_dir: Path
          ) -> tuple[Any, Any, list[str], dict[str, Path]]:
    """The closed-loop ride (with --compare, and the other strategies) under a progress bar,
    its files written into ``out_dir``: (the MPC run, the comparison or None, the ride day's
    lines, the files)."""
    from rich.progress import TextColumn

    from ebike_ocp.cli.ride_day import attach_ride_day, wind_lines
    from ebike_ocp.report.mpc import write_comparison_outputs, write_mpc_outputs
    from ebike_ocp.studies.closed_loop import compare_closed_loop, run_mpc

    comp, rte, ride_start = None, day.route, day.start
    with progress_bar(TextColumn("{task.completed:.1f}/{task.total:.1f} km"),
                      transient=True) as bar:
        task = bar.add_task("MPC ride", total=rte.total_distance_m / 1000.0)
        last = [0.0]

        def step(x_m: float) -> None:
            if x_m - last[0] >= 200.0 or x_m >= rte.total_distance_m - 1.0:
                last[0] = x_m
                bar.update(task, completed=x_m / 1000.0)

        if compare:
            def stage(name: str) -> None:
                bar.update(task, description=f"comparison: {name}")

            comp = compare_closed_loop(rte, params, sc, cfg, settings, dp=not no_dp,
                                       progress=stage, mpc_progress=step)
            run = comp.mpc
            _annotate(run, goal, rider_spec, params, rte)
            day_lines = attach_ride_day(run.trace, rte, ride_start)
            paths = write_comparison_outputs(comp, out_dir, route=rte)
        else:
            run, windy = day.ride(
                params, lambda r: run_mpc(r, params, sc, cfg, settings, progress=step),
                lambda res: res.trace, times="the MPC ride's own")
            _annotate(run, goal, rider_spec, params, rte)
            day_lines = wind_lines(run.trace) + attach_ride_day(run.trace, windy, ride_start)
            paths = write_mpc_outputs(run, out_dir, route=rte)
    return run, comp, day_lines, paths


def _check_spacing(rte: Any, replan_every: float, dx: float) -> None:
    """--replan-every and --dx shorter than the route, and the NLP within its budget."""
    if not replan_every < rte.total_distance_m:
        raise InputError(
            f"--replan-every {replan_every:g} m is not shorter than the route "
            f"({rte.total_distance_m:.0f} m): the MPC would never re-plan"
        )
    if not dx < rte.total_distance_m:
        raise InputError(
            f"--dx {dx:g} m is not shorter than the route ({rte.total_distance_m:.0f} m)"
        )
    check_nlp_budget(rte.total_distance_m, dx, 2, raise_hint="a shorter route")


def _annotate(run: Any, goal: Any, rider_spec: Any, params: Any, rte: Any) -> None:
    """The MPC run's summary with its goal, rider, intensity, rider-power steps and how to
    reproduce it."""
    from ebike_ocp.metrics.followable import attach_rider_power_steps
    from ebike_ocp.metrics.intensity import attach_intensity

    run.summary["goal"] = goal.to_dict()
    attach_rider(run.summary, rider_spec, params, run.summary["travel_time_s"])
    attach_intensity(run.summary, *run.trace.rider_power_record())
    attach_rider_power_steps(run.trace.table, run.summary, params)
    run.summary["reproduce"] = provenance(rte.source)


def _echo_run(s: dict[str, Any]) -> None:
    """The closed-loop ride's summary ``s``: status and times, re-plans, breaches, messages."""
    from ebike_ocp.support.durations import format_duration

    typer.echo(
        f"status {s['status']}  travel time {format_duration(s['travel_time_s'])}  "
        f"(first plan {format_duration(s['first_plan_time_s'])})  "
        f"final SOC {100 * s['final_soc']:.1f} %"
    )
    typer.echo(
        f"replans {s['replans']} ({s['replans_on_drift']} on drift), fallbacks {s['fallbacks']}; "
        f"replan time median {s['replan_time_median_s']:.3f} s, 95th "
        f"{s['replan_time_p95_s']:.3f} s, max {s['replan_time_max_s']:.3f} s; "
        f"closed loop {s['closed_loop_wall_time_s']:.1f} s"
    )
    b = s["breaches"]
    fac = s["rider_factor_estimate"]
    typer.echo(f"rider over-asked {b['rider_overask_steps']} steps "
               f"({b['rider_overask_over_1pct_steps']} by more than 1 %); battery empty "
               f"{b['battery_empty_time_s']:.0f} s; rider identified as "
               f"{', '.join(f'{k} x {v:.3f}' for k, v in fac.items())}")
    steps = steps_line(s, how=True)  # the same line as optimize's and dp's
    if steps is not None:
        typer.echo(steps)
    heat = heat_line(s)
    if heat is not None:
        typer.echo(heat)
    for msg in s["messages"]:
        typer.echo(f"  {msg}")


def _echo_comparison(comp: Any) -> None:
    """The comparison's table, a line a strategy, and its notes."""
    from ebike_ocp.support.durations import format_duration

    df = comp.table()
    for _, r in df.iterrows():
        typer.echo(f"  {r.strategy:<13} {r.status:<15} {format_duration(r.travel_time_s)}  "
                   f"{r.vs_open_loop_pct:+6.1f} %  over-asked {int(r.rider_overask_steps):>5}"
                   f"  battery empty {r.battery_empty_time_s:5.0f} s")
    for n in comp.notes:
        typer.echo(f"  note: {n}")
