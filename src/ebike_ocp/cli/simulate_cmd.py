"""``ebike-ocp simulate``: ride a route in the simulator with one strategy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import (
    attach_rider,
    echo_bike_and_goal,
    echo_written,
    resolve_rider_params,
    resolve_route,
)
from ebike_ocp.cli.export_cmd import check_export_options, check_export_route, export_into
from ebike_ocp.cli.feedback import set_quiet, working
from ebike_ocp.cli.guards import check_output_folder
from ebike_ocp.cli.options import (
    DtOption,
    EbikeOption,
    ExportOption,
    ForceOption,
    OutOption,
    ParamsOption,
    QuietOption,
    RiderOption,
    RouteArgument,
    StartOption,
    WindOption,
)
from ebike_ocp.io.atomic import result_set
from ebike_ocp.sim.registry import STRATEGY_NAMES


@app.command()
def simulate(
    route: RouteArgument = None,
    strategy: str = typer.Option(
        "aggressive", "--strategy", help=f"One of {', '.join(STRATEGY_NAMES)}."
    ),
    plan: Path = typer.Option(
        None, "--plan", help="Plan folder or plan.csv to ride (with --strategy plan)."
    ),
    params_file: ParamsOption = None,
    ebike: EbikeOption = None,
    rider: RiderOption = None,
    drivetrain: str = typer.Option("gears", "--drivetrain", help="gears or smooth."),
    dt: DtOption = 0.5,
    sample: float = typer.Option(50.0, "--sample", help="Spacing of the plan.csv rows, m."),
    out: OutOption = Path("out"),
    export: ExportOption = None,
    start: StartOption = None,
    wind: WindOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
) -> None:
    """Simulate one strategy; write plan.csv, summary.json and plan.png into OUT."""
    set_quiet(quiet)
    from ebike_ocp.plan.goal import strategy_goal

    check_export_options(export, start)
    check_output_folder(out, f"sim:{strategy}", force=force, reads=plan)
    with result_set(out, command="simulate") as rs:
        params, rider_spec = resolve_rider_params(params_file, rider, ebike=ebike)
        # the plan to follow is read first: its goal is the ride's, named in the first lines
        to_follow, plan_goal = plan, None
        if plan is not None and strategy == "plan":
            from ebike_ocp.plan.plan import Plan

            to_follow = Plan.read(plan)
            plan_goal = to_follow.summary.get("goal")
        goal = strategy_goal(strategy, plan_goal)
        echo_bike_and_goal(params)
        typer.echo(goal["description"])
        typer.echo(rider_spec.headline())
        rte = resolve_route(route)
        from ebike_ocp.cli.ride_day import (
            attach_ride_day,
            echo_ride_day,
            in_the_wind,
            ride_day_inputs,
            wind_lines,
        )
        ride_start, forecast = ride_day_inputs(rte, start, wind, params)
        check_export_route(rte, export)
        from ebike_ocp.report.plan_files import write_plan_outputs
        from ebike_ocp.sim import SimSettings, simulate_strategy

        settings = SimSettings(dt_s=dt, sample_m=sample, drivetrain=drivetrain)

        with working(f"riding {strategy} over {rte.name} in the simulator"):
            result, windy = in_the_wind(
                rte, forecast, ride_start, params,
                lambda r: simulate_strategy(r, params, strategy, plan=to_follow,
                                            settings=settings),
                lambda res: res.plan, times="the simulated ride's own")
        s = result.plan.summary
        s["goal"] = goal
        attach_rider(s, rider_spec, params, s["travel_time_s"])
        day_lines = wind_lines(result.plan) + attach_ride_day(result.plan, windy, ride_start)
        paths = write_plan_outputs(result.plan, rs.dir, route=rte)
        paths.update(export_into(rs.dir, export))
    _echo_ride(s)
    echo_ride_day(day_lines)
    typer.echo(echo_written([rs.final(p) for p in paths.values()]))


def _echo_ride(s: dict[str, Any]) -> None:
    """The simulated ride's summary in three lines."""
    from ebike_ocp.support.durations import format_duration

    typer.echo(
        f"{s['route']}: {s['route_distance_m'] / 1000:.1f} km, {s['climbing_m']:.0f} m climbing; "
        f"strategy {s['strategy']} ({s['drivetrain_model']}, dt {s['dt_s']:g} s)"
    )
    typer.echo(
        f"status {s['status']}  travel time {format_duration(s['travel_time_s'])}  "
        f"final SOC {100 * s['final_soc']:.1f} %  max SOF {100 * s['max_sof']:.1f} %"
    )
    typer.echo(
        f"stops {s['stops']}  rest {format_duration(s['rest_time_s'])}  battery "
        f"{s['battery_energy_wh']:.0f} Wh  rider {s['rider_work_wh']:.0f} Wh  "
        f"clipped steps {s['clipped_steps']}"
    )
