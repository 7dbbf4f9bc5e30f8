"""--wind: a forecast read (Open-Meteo JSON, CSV), reduced to rider height, interpolated in
time and place, refused when it misses the ride, and ridden at the plan's own times."""

from __future__ import annotations

import datetime as dt
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ebike_ocp.day import parse_start_spec, resolve_start
from ebike_ocp.day.forecast import HEIGHT_FACTOR, read_forecast, speed_and_from
from ebike_ocp.errors import InputError
from ebike_ocp.mesh.road import segment_headwinds_mps
from ebike_ocp.model import headwind_mps
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan
from ebike_ocp.routes import Route
from ebike_ocp.studies.forecast_ride import ride_the_forecast, wind_on_route

MARIN = (38.006192, -122.550926)


def open_meteo(path: Path, hours: range, speed_kmh: list[float], from_deg: list[float],
               lat: float = MARIN[0], lon: float = MARIN[1]) -> Path:
    obj = {"latitude": lat, "longitude": lon, "utc_offset_seconds": -7 * 3600,
           "timezone": "America/Los_Angeles",
           "hourly_units": {"time": "iso8601", "wind_speed_10m": "km/h",
                            "wind_direction_10m": "°"},
           "hourly": {"time": [f"2027-05-10T{h:02d}:00" for h in hours],
                      "wind_speed_10m": speed_kmh, "wind_direction_10m": from_deg}}
    path.write_text(json.dumps(obj))
    return path


def north_route(length_m: float = 20_000.0) -> Route:
    """A straight road due north from Mill Valley (heading 0)."""
    d = np.linspace(0.0, length_m, 201)
    lat = MARIN[0] + d / 111_195.0
    return Route(name="north", distance_m=d, elevation_m=np.zeros_like(d),
                 heading_rad=np.zeros_like(d), source="test", lat_deg=lat,
                 lon_deg=np.full_like(d, MARIN[1]))


def start_at(text: str):
    return resolve_start(parse_start_spec(text), MARIN)


def test_height_factor_is_the_log_profile() -> None:
    factor = HEIGHT_FACTOR
    assert factor == pytest.approx(math.log(1.0 / 0.03) / math.log(10.0 / 0.03))
    assert factor == pytest.approx(0.604, abs=1e-3)


def test_open_meteo_units_direction_and_hours(tmp_path: Path) -> None:
    fc = read_forecast(open_meteo(tmp_path / "f.json", range(6, 12), [36.0] * 6, [0.0] * 6))
    east, north = fc.at(np.array([MARIN[0]]), np.array([MARIN[1]]),
                        np.array([start_at("2027-05-10T08:30").time.timestamp()]))
    speed, from_deg = speed_and_from(east, north)
    # 36 km/h from the north at 10 m: 10 m/s blowing south, 6.04 m/s at rider height
    assert speed[0] == pytest.approx(10.0 * HEIGHT_FACTOR) and north[0] < 0.0
    assert math.cos(math.radians(from_deg[0])) == pytest.approx(1.0)
    first, last = fc.window(start_at("2027-05-10T08:30").time.tzinfo)
    assert first.isoformat() == "2027-05-10T06:00:00-07:00" and last.hour == 11


def test_a_turning_wind_passes_through_the_vector_mean(tmp_path: Path) -> None:
    """From the west at 08:00, from the north at 09:00: at 08:30 the mean of the two
    vectors (speed / sqrt 2, from the north-west), not a calm or a wind from the south-east."""
    fc = read_forecast(open_meteo(tmp_path / "f.json", range(7, 11), [36.0] * 4,
                                  [270.0, 270.0, 0.0, 0.0]))
    t = [start_at(f"2027-05-10T{x}").time.timestamp() for x in ("08:00", "08:30", "09:00")]
    speed, from_deg = speed_and_from(*fc.at(None, None, np.array(t)))
    turn = np.radians(from_deg)
    assert np.sin(turn) == pytest.approx([-1.0, -math.sqrt(0.5), 0.0], abs=1e-9)
    assert np.cos(turn) == pytest.approx([0.0, math.sqrt(0.5), 1.0], abs=1e-9)
    assert speed[1] == pytest.approx(10.0 * HEIGHT_FACTOR / math.sqrt(2.0))


def test_forecast_missing_the_ride_is_refused(tmp_path: Path) -> None:
    route = north_route()
    fc = read_forecast(open_meteo(tmp_path / "f.json", range(6, 10), [20.0] * 4, [0.0] * 4))
    with pytest.raises(InputError, match="hours"):
        fc.check_hours(start_at("2027-05-10T09:30").time, start_at("2027-05-10T10:30").time)
    far = read_forecast(open_meteo(tmp_path / "g.json", range(6, 10), [20.0] * 4, [0.0] * 4,
                                   lat=40.0))
    with pytest.raises(InputError, match="place"):
        # (the ignore below: the route has a position (the stub's None is the no-position case))
        far.check_place(route.lat_deg, route.lon_deg, route.distance_m)  # type: ignore[arg-type]
    (tmp_path / "bad.json").write_text('{"hourly": {"time": []}}')
    with pytest.raises(InputError, match="Open-Meteo"):
        read_forecast(tmp_path / "bad.json")


def test_csv_reads_local_times_and_kmh(tmp_path: Path) -> None:
    (tmp_path / "w.csv").write_text("time,wind_speed_kmh,wind_from_deg\n"
                                    "2027-05-10T07:00,18,180\n2027-05-10T09:00,18,180\n")
    fc = read_forecast(tmp_path / "w.csv", local_zone="America/Los_Angeles")
    assert not fc.placed
    assert fc.times[0] == dt.datetime(2027, 5, 10, 14, 0, tzinfo=dt.UTC).timestamp()
    speed, from_deg = speed_and_from(*fc.at(None, None, fc.times[:1]))
    assert speed[0] == pytest.approx(5.0 * HEIGHT_FACTOR) and from_deg[0] == pytest.approx(180.0)


def test_headwind_of_a_wind_field_is_the_models_equation() -> None:
    """Riding north: a wind from the north is a headwind of its speed, from the south a
    tailwind; a wind field equal to the parameters' constant wind gives their headwind."""
    p = Params()
    route = north_route()
    nodes = route.distance_m[::10]
    n = route.distance_m.size
    head = segment_headwinds_mps(route.with_wind(np.zeros(n), np.full(n, -4.0)), nodes, p)
    tail = segment_headwinds_mps(route.with_wind(np.zeros(n), np.full(n, 4.0)), nodes, p)
    assert head == pytest.approx(4.0) and tail == pytest.approx(-4.0)
    bend = north_route().with_wind(np.full(n, 3.0), np.full(n, -1.0))  # from 288.4 deg
    bend = Route(name="bend", distance_m=route.distance_m, elevation_m=route.elevation_m,
                 heading_rad=np.linspace(0.0, 2.0, n), source="t", wind_east_mps=bend.wind_east_mps,
                 wind_north_mps=bend.wind_north_mps)
    const = p.replace(environment={"wind_speed_mps": math.hypot(3.0, 1.0),
                                   "wind_from_deg": math.degrees(math.atan2(-3.0, 1.0))})
    expected = headwind_mps(bend.segment_headings(nodes), const)
    assert segment_headwinds_mps(bend, nodes, p) == pytest.approx(expected, abs=0.01)
    # and it survives a resample
    assert bend.resample(37.0).has_wind


def test_the_wind_is_met_at_the_plans_own_times(tmp_path: Path) -> None:
    """A stand-in method riding at 5 m/s into the headwind and 6 m/s without: the fixed point
    puts on each node the forecast at the moment the final plan passes it."""
    route = north_route()
    fc = read_forecast(open_meteo(tmp_path / "f.json", range(7, 11), [36.0, 36.0, 0.0, 0.0],
                                  [0.0] * 4))
    start = start_at("2027-05-10T07:30")

    def method(r: Route) -> Plan:
        hw = np.append(segment_headwinds_mps(r, r.distance_m, Params()), 0.0)
        v = 6.0 - hw / 6.0
        t = np.concatenate(([0.0], np.cumsum(np.diff(r.distance_m) / v[:-1])))
        z = np.zeros_like(t)
        cols = {c: z for c in PLAN_COLUMNS} | {"distance_m": r.distance_m, "time_s": t,
                                                "v_mps": v}
        table = pd.DataFrame(cols)
        return Plan(table=table, summary={"travel_time_s": float(t[-1])})

    plan, windy, info = ride_the_forecast(route, fc, start, method, tol_s=1.0)
    assert info["converged"] and len(info["rounds"]) >= 2
    expected = wind_on_route(route, fc, start, np.interp(route.distance_m, plan.column(
        "distance_m"), plan.column("time_s")))
    assert windy.wind_north_mps == pytest.approx(expected.wind_north_mps, abs=0.02)
    # the wind died from 08:00 to 09:00: the plan meets it fading, not at its 07:30 strength
    assert windy.wind_north_mps[-1] > windy.wind_north_mps[0]
    late = start_at("2027-05-10T10:00")
    with pytest.raises(InputError, match="hours"):
        ride_the_forecast(route, fc, late, method)


@pytest.mark.parametrize("name", ["wind.csv", "wind.json", "wind"])
def test_an_empty_forecast_file_is_called_empty(tmp_path, name: str) -> None:
    """An empty --wind file was "not JSON (Expecting value ...)" whatever its name: the
    format test asked whether its first character ("") is in "[{", which it always is."""
    f = tmp_path / name
    f.write_text("\n  \n")
    with pytest.raises(InputError, match="an empty file"):
        read_forecast(f)
