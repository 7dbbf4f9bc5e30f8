"""The steps the plan-writing commands share (``optimize``, ``dp``, ``simulate``; the MPC's
ride in part), in their order:

1. :meth:`PlanRunOptions.check`: ``--export``, ``--start`` and the output folder, before any
   work;
2. :meth:`PlanRunOptions.read` (:meth:`RideDay.read`): the ride's start and wind forecast on
   the route, checked;
3. :meth:`RideDay.ride`: the command's method on the route, under the forecast if there is one;
4. :meth:`RideDay.write`: the plan's summary completed, its files and exports written;
5. :meth:`PlanFiles.echo`: the ride day's lines and the ``wrote ...`` line.

Light at import: the ride day's modules (NumPy, the day, the exports) and the plan's writers
(matplotlib) are imported when a step runs, so that ``--help`` and a refused argument cost
neither.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import typer

from ebike_ocp.cli.common import attach_rider, check_speed_floor, echo_written
from ebike_ocp.cli.export_cmd import check_export_options, check_export_route, export_into
from ebike_ocp.cli.groups import option_group
from ebike_ocp.cli.guards import check_output_folder
from ebike_ocp.cli.options import ExportOption, ForceOption, StartOption, WindOption
from ebike_ocp.report.figure_process import FigureProcess

if TYPE_CHECKING:
    from ebike_ocp.day import RideStart
    from ebike_ocp.day.forecast import WindForecast
    from ebike_ocp.io.atomic import ResultSet
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import RiderSpec
    from ebike_ocp.plan.plan import Plan
    from ebike_ocp.routes import Route

R = TypeVar("R")


@dataclass(frozen=True)
class PlanFiles:
    """What :meth:`RideDay.write` wrote: the plan's summary (summary.json's dict), the ride
    day's lines to print, and the files by kind (in the command's staging folder)."""

    summary: dict[str, Any]
    day_lines: list[str]
    paths: dict[str, Path]

    def echo(self, final: Callable[[Path], Path]) -> None:
        """The closing lines: the ride day's, then ``wrote ...`` with each file where it
        ends up (``final``: the result set's staging path to its committed one)."""
        from ebike_ocp.cli.ride_day import echo_ride_day

        echo_ride_day(self.day_lines)
        typer.echo(echo_written([final(p) for p in self.paths.values()]))


@dataclass(frozen=True)
class RideDay:
    """The ride a plan-writing command plans: the route, the ride's start (``--start``; None
    without), the wind forecast (``--wind``; None without) and the formats to export with the
    plan (``--export``; None without)."""

    route: Route
    start: RideStart | None
    forecast: WindForecast | None
    export: str | None
    figures: FigureProcess | None = None

    @classmethod
    def read(cls, route: Route, params: Params, start: str | None, wind: Path | None,
             export: str | None, *, speed_floor: bool = True, figure: bool = False) -> RideDay:
        """The ride on ``route``, checked before any work: the start and the forecast
        (:func:`ebike_ocp.cli.ride_day.ride_day_inputs`), map exports that need positions,
        and (``speed_floor``) a route no ride can hold the minimum speed on (exit 3). With
        ``figure`` (a command that writes plan.png), the process that will draw it is started
        (:mod:`ebike_ocp.report.figure_process`): it imports matplotlib while the plan is made."""
        from ebike_ocp.cli.ride_day import ride_day_inputs

        ride_start, forecast = ride_day_inputs(route, start, wind, params)
        check_export_route(route, export)
        if speed_floor:
            check_speed_floor(route, params)
        return cls(route, ride_start, forecast, export,
                   FigureProcess.start() if figure else None)

    def ride(self, params: Params, method: Callable[[Route], R], plan_of: Callable[[R], Plan],
             *, times: str = "the plan's own") -> tuple[R, Route]:
        """``method``'s result on the route, under the forecast at the plan's own times if
        there is one, and the route with the wind it was solved for
        (:func:`ebike_ocp.cli.ride_day.in_the_wind`)."""
        from ebike_ocp.cli.ride_day import in_the_wind

        return in_the_wind(self.route, self.forecast, self.start, params, method, plan_of,
                           times=times)

    def write(self, plan: Plan, windy: Route, rs: ResultSet, rider: RiderSpec, params: Params,
              *, route: Route | None = None) -> PlanFiles:
        """Complete the plan's summary (its rider; its start, finish, daylight and wind) and
        write plan.csv, summary.json, plan.png and the exports into the result set ``rs``
        (its manifest records the options of the exports); ``windy``: the route with the wind
        the plan was solved for, ``route``: the one written beside the plan (default the
        day's)."""
        from ebike_ocp.cli.ride_day import attach_ride_day, wind_lines
        from ebike_ocp.report.plan_files import write_plan_outputs

        s = plan.summary
        attach_rider(s, rider, params, s["travel_time_s"])
        day_lines = wind_lines(plan) + attach_ride_day(plan, windy, self.start)
        paths = write_plan_outputs(plan, rs.dir, route=self.route if route is None else route,
                                   figures=self.figures)
        exported, record = export_into(rs.dir, self.export)
        paths.update(exported)
        rs.record.update(record)
        return PlanFiles(s, day_lines, paths)


@option_group
@dataclass(frozen=True)
class PlanRunOptions:
    """The options of a plan-writing command's steps: the exports (``--export``), the ride's
    start (``--start``) and wind forecast (``--wind``), and ``--force``."""

    export: ExportOption = None
    start: StartOption = None
    wind: WindOption = None
    force: ForceOption = False

    def check(self, out: Path, method: str, *, reads: Path | None = None) -> None:
        """Refuse, before any work, a bad ``--export`` or ``--start`` and an output folder
        ``out`` holding another kind of result than ``method``'s or the plan the command
        ``reads`` (without ``--force``; :func:`ebike_ocp.cli.guards.check_output_folder`)."""
        check_export_options(self.export, self.start)
        check_output_folder(out, method, force=self.force, reads=reads)

    def read(self, route: Route, params: Params, *, speed_floor: bool = True) -> RideDay:
        """The ride day on ``route`` (:meth:`RideDay.read`)."""
        return RideDay.read(route, params, self.start, self.wind, self.export,
                            speed_floor=speed_floor, figure=True)
