"""Synthetic rides of known CdA and Crr over a real road, from the project's model.

A rider on an unassisted bike rides part of a route in time steps of ``dt_s``: Eq. 1's
acceleration (:func:`ebike_ocp.model.acceleration_mps2`) with a power that rises with the grade,
coasting on descents and braking above ``v_brake_mps``; an optional headwind over a stretch.
The ride is written as a GPX file with power (or a FIT activity, with the e-bike's battery
level), as a bike computer would record it, so the fit and the review read it like any other
file. For tests and the documentation's must-show.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ebike_ocp.io.atomic import write_text_atomic, write_with_atomic
from ebike_ocp.model import acceleration_mps2, drive_force_n, road_force_n
from ebike_ocp.params import Params
from ebike_ocp.routes import Route


@dataclass(frozen=True)
class SyntheticRide:
    """The ride's samples (SI units), one per time step; ``x_m`` is the route distance."""

    time_s: NDArray[np.float64]
    x_m: NDArray[np.float64]
    v_mps: NDArray[np.float64]
    p_rider_w: NDArray[np.float64]
    brake_n: NDArray[np.float64]
    elevation_m: NDArray[np.float64]
    lat_deg: NDArray[np.float64]
    lon_deg: NDArray[np.float64]


def grade_power_w(grade: float, base_w: float = 170.0, per_grade_w: float = 2500.0,
                  max_w: float = 380.0) -> float:
    """A rider's power for the grade: base on the flat, more uphill, none below -3 %, W."""
    if grade < -0.03:
        return 0.0
    return float(np.clip(base_w + per_grade_w * grade, 0.0, max_w))


def simulate_ride(route: Route, p: Params, start_m: float, end_m: float, *, dt_s: float = 1.0,
                  v_brake_mps: float = 14.0,
                  headwind: Callable[[float], float] | None = None,
                  power: Callable[[float, float], float] | None = None) -> SyntheticRide:
    """Ride ``route`` from ``start_m`` to ``end_m`` with the bike of ``p`` (its CdA and Crr are
    the truth a fit should find). ``power(grade, t_s)`` is the rider's crank power, W (default
    :func:`grade_power_w`); ``headwind(x_m)`` m/s (default still air)."""
    grade_at = np.gradient(route.elevation_m, route.distance_m)
    power = power or (lambda g, _t: grade_power_w(g))
    t, x, v = 0.0, float(start_m), 6.0
    rows: list[tuple[float, float, float, float, float]] = []
    while x < end_m:
        g = float(np.interp(x + 0.5 * v * dt_s, route.distance_m, grade_at))
        wind = headwind(x) if headwind is not None else 0.0
        pr = power(g, t)
        fd = float(drive_force_n(v, pr, 0.0, p))
        acc = float(acceleration_mps2(v, fd, 0.0, g, wind, p))
        brake = 0.0
        if v + acc * dt_s > v_brake_mps:  # hold the speed with the brake
            brake = (v + acc * dt_s - v_brake_mps) / dt_s * p.total_mass_kg
        rows.append((t, x, v, pr, brake))
        v_mid = v + 0.5 * dt_s * float(acceleration_mps2(v, fd, brake, g, wind, p))
        fd_mid = float(drive_force_n(v_mid, pr, 0.0, p))
        v_new = max(v + dt_s * float(acceleration_mps2(v_mid, fd_mid, brake, g, wind, p)), 1.0)
        x += 0.5 * (v + v_new) * dt_s
        v = v_new
        t += dt_s
    arr = np.array(rows)
    lat, lon = route.position_at(arr[:, 1])
    return SyntheticRide(time_s=arr[:, 0], x_m=arr[:, 1], v_mps=arr[:, 2], p_rider_w=arr[:, 3],
                         brake_n=arr[:, 4], elevation_m=route.elevation_at(arr[:, 1]),
                         lat_deg=lat, lon_deg=lon)


def write_ride_gpx(ride: SyntheticRide, path: str | Path, *, with_power: bool = True,
                   start: dt.datetime = dt.datetime(2026, 6, 1, 8, 0, tzinfo=dt.UTC)) -> Path:
    """Write the ride as a GPX track with elevation, time and (optionally) power."""
    pts = []
    for t, lat, lon, ele, pw in zip(ride.time_s, ride.lat_deg, ride.lon_deg, ride.elevation_m,
                                    ride.p_rider_w, strict=True):
        stamp = (start + dt.timedelta(seconds=float(t))).strftime("%Y-%m-%dT%H:%M:%SZ")
        ext = f"<extensions><power>{pw:.0f}</power></extensions>" if with_power else ""
        pts.append(f'<trkpt lat="{lat:.7f}" lon="{lon:.7f}"><ele>{ele:.2f}</ele>'
                   f"<time>{stamp}</time>{ext}</trkpt>")
    text = ('<?xml version="1.0" encoding="UTF-8"?>\n<gpx version="1.1" creator="ebike-ocp '
            'synthetic ride" xmlns="http://www.topografix.com/GPX/1/1">\n<trk><name>synthetic '
            "ride</name><trkseg>\n" + "\n".join(pts) + "\n</trkseg></trk></gpx>\n")
    write_text_atomic(path, text)
    return Path(path)


def ride_of_plan(distance_m: NDArray, time_s: NDArray, p_rider_w: NDArray, route: Route,
                 to_m: float) -> SyntheticRide:
    """A plan ridden exactly to ``to_m``, sampled every second as a bike computer would record
    it: the position where the plan is at each second, the rider's power of the plan's row
    the second lies in (each row's control holds until the next). Re-planning the rest from
    it must give back the plan's own rest (the principle of optimality)."""
    t_end = float(np.interp(to_m, distance_m, time_s))
    grid = np.arange(0.0, np.floor(t_end) + 1.0)
    x = np.interp(grid, time_s, distance_m)
    row = np.clip(np.searchsorted(time_s, grid, side="right") - 1, 0, len(time_s) - 2)
    lat, lon = route.position_at(x)
    return SyntheticRide(time_s=grid, x_m=x, v_mps=np.gradient(x, grid),
                         p_rider_w=np.asarray(p_rider_w, dtype=float)[row],
                         brake_n=np.zeros_like(x), elevation_m=route.elevation_at(x),
                         lat_deg=lat, lon_deg=lon)


def write_ride_fit(ride: SyntheticRide, path: str | Path, *,
                   battery_soc: NDArray[np.float64] | None = None,
                   start: dt.datetime = dt.datetime(2026, 6, 1, 8, 0, tzinfo=dt.UTC)) -> Path:
    """Write the ride as a FIT activity (Garmin's FIT SDK): a record a second with position,
    altitude, distance, speed and power, and, with ``battery_soc`` (0-1 per sample), the
    e-bike's ``ebike_battery_level`` (%)."""
    from garmin_fit_sdk import Encoder, Profile

    mesg = Profile["mesg_num"]
    enc = Encoder()
    enc.on_mesg(mesg["FILE_ID"], {"type": "activity", "manufacturer": "development",
                                  "product": 0, "time_created": start, "serial_number": 1})
    semi = 2**31 / 180.0
    x0 = float(ride.x_m[0])
    for i, t in enumerate(ride.time_s):
        record = {
            "timestamp": start + dt.timedelta(seconds=float(t)),
            "position_lat": round(float(ride.lat_deg[i]) * semi),
            "position_long": round(float(ride.lon_deg[i]) * semi),
            "altitude": float(ride.elevation_m[i]), "distance": float(ride.x_m[i]) - x0,
            "speed": float(ride.v_mps[i]), "power": round(float(ride.p_rider_w[i])),
        }
        if battery_soc is not None:
            record["ebike_battery_level"] = round(100.0 * float(battery_soc[i]))
        enc.on_mesg(mesg["RECORD"], record)
    data = bytes(enc.close())
    write_with_atomic(path, lambda f: f.write(data))
    return Path(path)


def climbed_elevation_m(route: Route, ride: SyntheticRide, p: Params) -> NDArray[np.float64]:
    """The rise the model's rider climbed, m, from the ride's first elevation: Eq. 1's gravity
    work per metre of route distance over m g (:func:`ebike_ocp.model.road_force_n` without
    rolling resistance: sin(theta) of the grade at each step's middle), summed.

    Eq. 1 takes a metre of route distance as a metre ridden and the grade as rise over
    horizontal run, so it climbs sin(theta) per metre where the route's elevation rises
    tan(theta): over the climbs of the century's km 10-40 that is enough to bias a drag fit on
    the route's elevation (CdA +0.9 %, Crr -4.8 %; on this elevation -0.03 %, +0.06 %).
    """
    grade_at = np.gradient(route.elevation_m, route.distance_m)
    x_mid = 0.5 * (ride.x_m[1:] + ride.x_m[:-1])
    level = dataclasses.replace(p, bike=dataclasses.replace(p.bike, rolling_resistance=0.0))
    m_g = p.total_mass_kg * p.environment.gravity_mps2
    sin_theta = np.asarray(road_force_n(np.interp(x_mid, route.distance_m, grade_at), level),
                           dtype=float) / m_g
    rise = np.concatenate(([0.0], np.cumsum(sin_theta * np.diff(ride.x_m))))
    return float(ride.elevation_m[0]) + rise
