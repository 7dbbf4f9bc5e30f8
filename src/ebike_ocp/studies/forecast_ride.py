"""Riding a wind forecast: the wind at each point of the route at the moment the plan passes
it, found as a fixed point of the plan's own times.

The wind a plan meets depends on when it gets there, and when it gets there depends on the
wind. Starting from the forecast at the start time everywhere, each round solves (or rides)
the route with the wind at the times of the previous round's plan, until the times at every
point of the route change by less than ``tol_s`` (at most ``max_rounds`` rounds; the
summary says how it went). The method is any callable from a route to a plan: the NLP, the
DP, the simulator (whose own clock gives its times) or the MPC's closed loop.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.day import RideStart
from ebike_ocp.day.forecast import (
    HEIGHT_FACTOR,
    RIDER_HEIGHT_M,
    ROUGHNESS_M,
    WindForecast,
    speed_and_from,
)
from ebike_ocp.errors import InputError
from ebike_ocp.mesh.road import segment_headwinds_mps
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route

DEFAULT_TOL_S = 30.0
DEFAULT_MAX_ROUNDS = 5


def check_forecast_covers(route: Route, forecast: WindForecast, start: RideStart) -> None:
    """Refuse before any work a forecast whose places miss the route or whose hours begin
    after the start (the finish is checked against each round's plan)."""
    if route.lat_deg is None or route.lon_deg is None:
        if forecast.placed:
            raise InputError(f"ride_day.wind {forecast.source}: the route has no positions, so a "
                             "forecast by place cannot be put on it (use a CSV without "
                             "lat_deg / lon_deg)")
    else:
        forecast.check_place(route.lat_deg, route.lon_deg, route.distance_m)
    forecast.check_hours(start.time, start.time)


def wind_on_route(route: Route, forecast: WindForecast, start: RideStart,
                  elapsed_s: np.ndarray) -> Route:
    """``route`` with the forecast's wind at rider height at each node, at the moment
    ``start + elapsed_s`` (one value per node) the plan passes it."""
    epoch = start.time.timestamp() + np.asarray(elapsed_s, dtype=float)
    east, north = forecast.at(route.lat_deg, route.lon_deg, epoch)
    return route.with_wind(east, north)


def node_times_s(plan: Plan, route: Route) -> np.ndarray:
    """The plan's elapsed time at each node of the route, s."""
    return np.interp(route.distance_m, plan.column("distance_m"), plan.column("time_s"))


def ride_the_forecast(
    route: Route,
    forecast: WindForecast,
    start: RideStart,
    method: Callable[[Route], Plan],
    *,
    tol_s: float = DEFAULT_TOL_S,
    max_rounds: int = DEFAULT_MAX_ROUNDS,
    times: str = "the plan's own",
) -> tuple[Plan, Route, dict[str, Any]]:
    """Solve ``method`` on ``route`` under the forecast at the plan's own times (the module
    docstring). Returns the last plan, the route with the wind it was solved for, and what
    summary.json records (``wind_forecast``).

    Raises:
        InputError: the forecast does not cover the ride's place or hours.
    """
    check_forecast_covers(route, forecast, start)
    elapsed = np.zeros_like(route.distance_m)
    rounds: list[dict[str, float]] = []
    for _ in range(max_rounds):
        windy = wind_on_route(route, forecast, start, elapsed)
        plan = method(windy)
        new = node_times_s(plan, route)
        forecast.check_hours(start.time, start.at(float(new[-1])))
        change = float(np.max(np.abs(new - elapsed)))
        rounds.append({"travel_time_s": float(plan.travel_time_s), "max_time_change_s": change})
        elapsed = new
        if change < tol_s:
            break
    first, last = forecast.window(start.time.tzinfo)
    info = {
        "source": forecast.source,
        "hours": [first.isoformat(), last.isoformat()],
        "places": [[float(a), float(b)] for a, b in
                   zip(forecast.lat_deg, forecast.lon_deg, strict=True)],
        "height_factor": HEIGHT_FACTOR,
        "profile": f"logarithmic, z0 {ROUGHNESS_M} m (open country), 10 m to "
                   f"{RIDER_HEIGHT_M} m",
        "times": f"{times} times (fixed point, tolerance {tol_s:g} s)",
        "rounds": rounds,
        "converged": rounds[-1]["max_time_change_s"] < tol_s,
    }
    return plan, windy, info


def add_wind_columns(plan: Plan, route: Route, params: Params) -> Plan:
    """``plan`` with plan.csv's ``headwind_mps`` (> 0 against the rider, the mean over the
    segment that starts at each row, as the methods ride it), ``wind_speed_mps`` and
    ``wind_from_deg`` (at rider height) and the road's ``heading_deg`` at each row."""
    x = plan.column("distance_m")
    seg = segment_headwinds_mps(route, x, params)
    table = plan.table.copy()
    table["headwind_mps"] = np.append(seg, seg[-1])
    table["heading_deg"] = np.degrees(route.heading_at(x)) % 360.0
    if route.wind_east_mps is not None and route.wind_north_mps is not None:
        speed, from_deg = speed_and_from(np.interp(x, route.distance_m, route.wind_east_mps),
                                         np.interp(x, route.distance_m, route.wind_north_mps))
        table["wind_speed_mps"], table["wind_from_deg"] = speed, from_deg
    return dataclasses.replace(plan, table=pd.DataFrame(table))
