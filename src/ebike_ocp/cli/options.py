"""The options several commands share, each defined once (typer ``Annotated`` aliases).

A command declares ``rider: RiderOption = None``: the name, the help and the type live here;
the default stays in the command's signature where it differs between commands (``--out``:
``out``, ``out/comparison``, ``out/validation``). Options whose meaning differs between the
commands (``--dx``: the NLP's mesh, the DP's stage length, the MPC's mesh; ``--drivetrain``:
the model each method rides; ``--max-memory-mb``: the NLP's or the DP's estimate) are declared
by each command with its own help.

The options every riding command takes together (the route, ``--params``, ``--ebike``,
``--rider``) are one group, :class:`RideInputs` (:mod:`ebike_ocp.cli.groups`); the
plan-writing commands' ``--export``, ``--start``, ``--wind`` and ``--force`` are
:class:`ebike_ocp.cli.plan_run.PlanRunOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ebike_ocp.cli.common import (
    EBIKE_HELP,
    RIDER_HELP,
    check_speed_floor,
    echo_inputs,
    resolve_rider_params,
    resolve_route,
)
from ebike_ocp.cli.groups import option_group

if TYPE_CHECKING:
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import RiderSpec
    from ebike_ocp.routes import Route

RouteArgument = Annotated[str, typer.Argument(
    help="Route file (GPX, CSV, TCX, FIT) or bundled name; default: the century.")]
"""The route a riding command rides (default None: the bundled century)."""

ParamsOption = Annotated[Path, typer.Option("--params", help="TOML file of parameter overrides.")]
EbikeOption = Annotated[str, typer.Option("--ebike", help=EBIKE_HELP)]
RiderOption = Annotated[str, typer.Option("--rider", help=RIDER_HELP)]
FollowableOption = Annotated[bool, typer.Option("--followable", help=(
    "A plan a rider can follow: rider power steps of at most 50 W at steady grade, at least "
    "50 W of rider and motor on climbs; about 1.7x the CPU (docs/followable.md)."))]
SocFinalOption = Annotated[float, typer.Option("--soc-final",
                                               help="Lower bound on the final SOC.")]
DtOption = Annotated[float, typer.Option("--dt", help="Simulation step, s.")]
OutOption = Annotated[Path, typer.Option("--out", help="Output folder.")]
ExportOption = Annotated[str, typer.Option(
    "--export", help="Also export the plan: fit-course, fit-workout, gpx, zwo, page, "
                     "comma-separated, or all (see `ebike-ocp export`).")]
START_HELP = (
    "Start: 2027-05-10T07:30 (local time at the route's start, its time zone found from the "
    "start position), 2027-05-10T07:30+02:00 (an explicit UTC offset), or HH:MM (today's "
    "date in the route's time zone). Gives summary.json start_time, finish_time, sunrise, "
    "sunset, a warning for riding in the dark, and clock times on the exports.")
StartOption = Annotated[str, typer.Option("--start", help=START_HELP)]
WindOption = Annotated[Path, typer.Option(
    "--wind", help="A wind forecast: Open-Meteo hourly JSON (wind_speed_10m, "
                   "wind_direction_10m) or a CSV (time, wind_speed_mps, wind_from_deg[, lat_deg, "
                   "lon_deg]); needs --start. The wind at each point when the plan passes it "
                   "(a fixed point of the plan's times), reduced to rider height; replaces "
                   "the parameters' constant wind.")]
ForceOption = Annotated[bool, typer.Option(
    "--force", help="Replace a different kind of result in OUT.")]
QuietOption = Annotated[bool, typer.Option(
    "--quiet", "-q", help="No progress and no notices on stderr (the results are still "
                          "printed, errors too).")]


@option_group
@dataclass(frozen=True)
class RideInputs:
    """What a riding command rides: the route and the parameters, with the bike of ``--ebike``,
    the rider of ``--rider`` (:func:`ebike_ocp.cli.common.resolve_rider_params`) and, with
    ``--followable``, the limits of a plan a rider can follow."""

    route: RouteArgument = None
    params_file: ParamsOption = None
    ebike: EbikeOption = None
    rider: RiderOption = None
    followable: FollowableOption = False

    def params_and_rider(self) -> tuple[Params, RiderSpec]:
        """The parameters (with ``--followable``'s limits) and the rider spec."""
        params, rider = resolve_rider_params(self.params_file, self.rider, ebike=self.ebike)
        if self.followable:
            from ebike_ocp.params import with_followable_limits

            params = with_followable_limits(params)
        return params, rider

    def load_route(self) -> Route:
        """The route (:func:`ebike_ocp.cli.common.resolve_route`)."""
        return resolve_route(self.route)

    def fastest_ride(self) -> tuple[Params, RiderSpec, Route]:
        """The inputs of a command that plans the fastest ride (compare, validate): the
        parameters and rider, the route, checked against the speed floor (the command says
        them on stdout, :meth:`echo_fastest_ride`, once its own checks pass)."""
        params, rider_spec = self.params_and_rider()
        rte = self.load_route()
        check_speed_floor(rte, params)
        return params, rider_spec, rte

    @staticmethod
    def echo_fastest_ride(params: Params, rider_spec: RiderSpec) -> None:
        """The first lines of a command that plans the fastest ride: the bike, the goal and
        the rider (:func:`ebike_ocp.cli.common.echo_inputs`), once the inputs are accepted."""
        from ebike_ocp.plan.goal import RideGoal

        echo_inputs(params, RideGoal(), rider_spec)
