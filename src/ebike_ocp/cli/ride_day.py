"""``--start`` of the plan-writing commands: the dated start in the route's time zone, the
daylight on that day, and what summary.json records of them."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np
import typer

from ebike_ocp.day import RideStart, daylight_at, start_at
from ebike_ocp.errors import InputError
from ebike_ocp.export.cues import CueSheet
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route

if TYPE_CHECKING:
    from ebike_ocp.day.forecast import WindForecast

R = TypeVar("R")


def route_start(route: Route, start: str | None) -> RideStart | None:
    """The ride's start from ``--start`` at the route's first position (None without it).

    Raises:
        InputError: a bad ``--start``, or a local time on a route without positions.
    """
    if start is None:
        return None
    position = ((float(route.lat_deg[0]), float(route.lon_deg[0]))
                if route.lat_deg is not None and route.lon_deg is not None else None)
    return start_at(start, position)


def attach_ride_day(plan: Plan, route: Route, ride_start: RideStart | None) -> list[str]:
    """Add ``start_time``, ``finish_time``, ``time_zone``, ``sunrise``, ``sunset`` and the
    darkness ``warnings`` to the plan's summary; return the lines to print."""
    if ride_start is None:
        return []
    s = plan.summary
    s.update(ride_start.summary(plan.travel_time_s))
    lines = [f"start {ride_start.iso()} ({ride_start.zone}, {ride_start.note}), finish "
             f"{ride_start.iso(plan.travel_time_s)}"]
    if route.lat_deg is None or route.lon_deg is None:
        return lines
    day = daylight_at(float(route.lat_deg[0]), float(route.lon_deg[0]), ride_start)
    s.update(day.summary())
    sheet = dataclasses.replace(CueSheet.from_plan(plan, start=ride_start), daylight=day)
    warnings = sheet.warnings()
    s["daylight_warnings"] = warnings
    lines.append(f"sunrise {s['sunrise'] or day.polar}, sunset {s['sunset'] or day.polar}")
    return lines + [f"WARNING {w}" for w in warnings]


def echo_ride_day(lines: list[str]) -> None:
    """Print what :func:`attach_ride_day` returned."""
    for line in lines:
        typer.echo(line)



def read_wind(wind: Path | None, route: Route, ride_start: RideStart | None,
              params: Params) -> WindForecast | None:
    """``--wind FILE``: the forecast, checked to cover the ride's place and start (None
    without the option).

    Raises:
        InputError: no ``--start``, an unreadable file, or a forecast that misses the ride.
    """
    if wind is None:
        return None
    from ebike_ocp.day.forecast import read_forecast
    from ebike_ocp.studies.forecast_ride import check_forecast_covers

    if ride_start is None:
        raise InputError("--wind needs --start: the forecast's hours are read against the "
                         "ride's (for example --start 2027-05-10T07:30)")
    zone = ride_start.zone if "/" in ride_start.zone else None
    forecast = read_forecast(wind, local_zone=zone)
    check_forecast_covers(route, forecast, ride_start)
    if params.environment.wind_speed_mps != 0.0:
        typer.echo(f"note: the forecast replaces the parameters' constant wind "
                   f"({3.6 * params.environment.wind_speed_mps:.1f} km/h)")
    return forecast


def ride_day_inputs(route: Route, start: str | None, wind: Path | None, params: Params
                    ) -> tuple[RideStart | None, WindForecast | None]:
    """``--start`` and ``--wind`` of a command that rides: the ride's start in the route's
    zone and the forecast checked against it (:func:`route_start`, :func:`read_wind`)."""
    ride_start = route_start(route, start)
    return ride_start, read_wind(wind, route, ride_start, params)


def in_the_wind(route: Route, forecast: WindForecast | None, ride_start: RideStart | None,
                params: Params, method: Callable[[Route], R], plan_of: Callable[[R], Plan],
                *, times: str = "the plan's own") -> tuple[R, Route]:
    """Run ``method`` on the route, under the forecast at the plan's own times if there is
    one (:func:`ebike_ocp.studies.forecast_ride.ride_the_forecast`); the plan gets plan.csv's
    ``headwind_mps`` and summary.json's ``wind_forecast``. Returns the last result and the
    route with the wind it was solved for."""
    if forecast is None or ride_start is None:
        return method(route), route
    from ebike_ocp.studies.forecast_ride import add_wind_columns, ride_the_forecast

    last: list[R] = []

    def solve(r: Route) -> Plan:
        last[:] = [method(r)]
        return plan_of(last[0])

    plan, windy, info = ride_the_forecast(route, forecast, ride_start, solve, times=times)
    result = last[0]
    windy_plan = add_wind_columns(plan, windy, params)
    plan.table = windy_plan.table  # the result's own plan object, with the columns
    plan.summary["wind_forecast"] = info
    return result, windy


def wind_lines(plan: Plan) -> list[str]:
    """What the output says of the forecast (nothing without one)."""
    info = plan.summary.get("wind_forecast")
    if info is None:
        return []
    hw = plan.column("headwind_mps")
    # each row's wind holds over its interval (to the next row): weighted by distance and by
    # time, not a plain mean of rows that are dense where the mesh was refined
    x, t = plan.column("distance_m"), plan.column("time_s")
    by_km, by_h = (float(np.average(hw[:-1], weights=np.diff(w))) if len(w) > 1 else
                   float(hw[0]) for w in (x, t))
    r = info["rounds"]
    return [f"wind: {info['source']} at rider height (x {info['height_factor']:.2f} of 10 m), "
            f"at {info['times']}: {len(r)} rounds, the last moved the times by "
            f"{r[-1]['max_time_change_s']:.0f} s" + ("" if info["converged"] else
                                                     " (NOT converged)"),
            f"headwind along the plan {hw.min() * 3.6:+.1f} .. {hw.max() * 3.6:+.1f} km/h "
            f"(mean {by_km * 3.6:+.1f} km/h over the distance, {by_h * 3.6:+.1f} km/h over the "
            "time; > 0 against the rider)"]
