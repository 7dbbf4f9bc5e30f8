"""``ebike-ocp simulate``: ride a route in the simulator with one strategy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_inputs
from ebike_ocp.cli.feedback import set_quiet, working
from ebike_ocp.cli.groups import option_groups
from ebike_ocp.cli.options import DtOption, OutOption, QuietOption, RideInputs
from ebike_ocp.cli.plan_run import PlanRunOptions
from ebike_ocp.io.atomic import result_set
from ebike_ocp.sim.registry import STRATEGY_NAMES


@app.command()
@option_groups
def simulate(
    *,
    strategy: str = typer.Option(
        "aggressive", "--strategy", help=f"One of {', '.join(STRATEGY_NAMES)}."
    ),
    plan: Path = typer.Option(
        None, "--plan", help="Plan folder or plan.csv to ride (with --strategy plan)."
    ),
    inputs: RideInputs,
    drivetrain: str = typer.Option("gears", "--drivetrain", help="gears or smooth."),
    dt: DtOption = 0.5,
    sample: float = typer.Option(50.0, "--sample", help="Spacing of the plan.csv rows, m."),
    out: OutOption = Path("out"),
    plan_run: PlanRunOptions,
    quiet: QuietOption = False,
) -> None:
    """Simulate one strategy; write plan.csv, summary.json and plan.png into OUT."""
    set_quiet(quiet)
    from ebike_ocp.plan.goal import strategy_goal

    plan_run.check(out, f"sim:{strategy}", reads=plan)
    with result_set(out, command="simulate") as rs:
        params, rider_spec = inputs.params_and_rider()
        # the plan to follow is read first: its goal is the ride's, named in the first lines
        to_follow, plan_goal = plan, None
        if plan is not None and strategy == "plan":
            from ebike_ocp.plan.plan import Plan

            to_follow = Plan.read(plan)
            plan_goal = to_follow.summary.get("goal")
        goal = strategy_goal(strategy, plan_goal)
        day = plan_run.read(inputs.load_route(), params, speed_floor=False)
        # the inputs are accepted: what is ridden, on stdout (a refusal above prints nothing)
        echo_inputs(params, goal["description"], rider_spec)
        from ebike_ocp.sim import SimSettings, simulate_strategy

        settings = SimSettings(dt_s=dt, sample_m=sample, drivetrain=drivetrain)

        with working(f"riding {strategy} over {day.route.name} in the simulator"):
            result, windy = day.ride(
                params, lambda r: simulate_strategy(r, params, strategy, plan=to_follow,
                                                    settings=settings),
                lambda res: res.plan, times="the simulated ride's own")
        result.plan.summary["goal"] = goal
        files = day.write(result.plan, windy, rs.dir, rider_spec, params)
    _echo_ride(files.summary)
    files.echo(rs.final)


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
