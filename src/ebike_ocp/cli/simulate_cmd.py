"""``ebike-ocp simulate``: ride a route in the simulator with one strategy."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_inputs, heat_line
from ebike_ocp.cli.feedback import set_quiet, working
from ebike_ocp.cli.groups import option_groups
from ebike_ocp.cli.options import DtOption, OutOption, QuietOption, RideInputs
from ebike_ocp.cli.plan_run import PlanRunOptions
from ebike_ocp.io.atomic import result_set
from ebike_ocp.sim.registry import STRATEGY_NAMES, check_strategy

if TYPE_CHECKING:
    from ebike_ocp.cli.plan_inputs import PlanRide
    from ebike_ocp.plan.plan import Plan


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
        # the plan to follow is read first: its goal is the ride's, named in the first lines,
        # and its bike and rider ride it unless --ebike, --rider or --params say otherwise
        to_follow, ride = _plan_to_follow(strategy, plan, inputs)
        params, rider_spec = ride.params, ride.rider
        goal = strategy_goal(strategy, None if to_follow is None
                             else to_follow.summary.get("goal"))
        day = plan_run.read(inputs.load_route(), params, speed_floor=False)
        if to_follow is not None:  # a plan this bike cannot ride: refused before the header
            from ebike_ocp.sim.strategies.follower import PlanFollower

            PlanFollower(to_follow).check_fits(params, day.route.total_distance_m)
        # the inputs are accepted: what is ridden, on stdout (a refusal above prints nothing)
        echo_inputs(params, goal["description"], rider_spec)
        ride.echo()
        from ebike_ocp.sim import SimSettings, simulate_strategy

        settings = SimSettings(dt_s=dt, sample_m=sample, drivetrain=drivetrain)

        with working(f"riding {strategy} over {day.route.name} in the simulator"):
            result, windy = day.ride(
                params, lambda r: simulate_strategy(r, params, strategy, plan=to_follow,
                                                    settings=settings),
                lambda res: res.plan, times="the simulated ride's own")
        result.plan.summary["goal"] = goal
        files = day.write(result.plan, windy, rs, rider_spec, params)
    _echo_ride(files.summary)
    files.echo(rs.final)


def _plan_to_follow(strategy: str, plan: Path | None,
                    inputs: RideInputs) -> tuple[Plan | None, PlanRide]:
    """The plan ``--strategy plan`` follows (None: another strategy, or no ``--plan``) and
    the bike and rider that ride (:func:`ebike_ocp.cli.plan_inputs.plan_ride`)."""
    from ebike_ocp.cli.plan_inputs import PlanRide, plan_ride

    check_strategy(strategy, plan)  # before the header: the plan strategy needs a plan
    if plan is None:
        return None, PlanRide(*inputs.params_and_rider())
    from ebike_ocp.plan.plan import Plan

    to_follow = Plan.read(plan)
    return to_follow, plan_ride(inputs, to_follow, plan)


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
    heat = heat_line(s)
    if heat is not None:
        typer.echo(heat)
