"""A wind forecast (``--wind FILE``): read, checked to cover the ride, and interpolated to a
position and a moment, then reduced from 10 m to the rider's height.

Formats:

* **Open-Meteo's hourly JSON** (``/v1/forecast?...&hourly=wind_speed_10m,wind_direction_10m``):
  ``hourly.time`` (local time of the response's ``utc_offset_seconds``, or ISO with an
  offset), ``hourly.wind_speed_10m`` and ``hourly.wind_direction_10m`` (the direction the wind
  blows *from*, degrees clockwise from north), their units from ``hourly_units`` (km/h, m/s,
  mph, kn; deg); ``latitude`` / ``longitude`` place it. A JSON list of such objects (a request
  for several coordinates) is a forecast at several places.
* **A simple CSV**: ``time`` (ISO 8601; without an offset, local time at the route's start),
  ``wind_speed_mps`` (or ``wind_speed_kmh``), ``wind_from_deg``, and optionally ``lat_deg``,
  ``lon_deg`` (one place per distinct pair; without them the forecast holds everywhere).

Interpolation: linear in time, and inverse-distance-squared between places, both on the
wind's east and north components (so a wind that turns passes through the vector mean, not
through the other side of the compass).

Height: the forecast is at 10 m; the rider meets the wind at about ``RIDER_HEIGHT_M`` above
the road. The neutral logarithmic profile u(z) = u(10 m) ln(z / z0) / ln(10 m / z0) with the
roughness length ``ROUGHNESS_M`` of open country (WMO / Wieringa class "open", 0.03 m) gives
the factor ``HEIGHT_FACTOR`` = ln(1.0 / 0.03) / ln(10 / 0.03) = 0.604.

Coverage: every moment of the ride must lie within the forecast's hours, and every point of
the route within ``MAX_PLACE_DISTANCE_M`` of one of its places; otherwise it is refused.
"""

from __future__ import annotations

import csv
import datetime as dt
import json
import math
from dataclasses import dataclass
from pathlib import Path
from zoneinfo import ZoneInfo

import numpy as np

from ebike_ocp.errors import InputError

RIDER_HEIGHT_M = 1.0
ROUGHNESS_M = 0.03
FORECAST_HEIGHT_M = 10.0
HEIGHT_FACTOR = math.log(RIDER_HEIGHT_M / ROUGHNESS_M) / math.log(FORECAST_HEIGHT_M / ROUGHNESS_M)
MAX_PLACE_DISTANCE_M = 50_000.0

_SPEED_UNITS = {"km/h": 1 / 3.6, "kmh": 1 / 3.6, "m/s": 1.0, "ms": 1.0, "mph": 0.44704,
                "kn": 0.514444, "knots": 0.514444}
_EARTH_RADIUS_M = 6_371_008.8


def _distance_m(lat1: np.ndarray, lon1: np.ndarray, lat2: float, lon2: float) -> np.ndarray:
    """Great-circle distance, m (haversine)."""
    p1, p2 = np.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2) - np.radians(lon1)
    a = np.sin(dp / 2) ** 2 + np.cos(p1) * math.cos(p2) * np.sin(dl / 2) ** 2
    return 2 * _EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


@dataclass(frozen=True)
class WindForecast:
    """Hourly wind at one or more places, at 10 m.

    Attributes:
        source: the file.
        times: UTC epoch seconds of the hours, increasing (T).
        lat_deg, lon_deg: the places (P), or empty arrays (the forecast holds everywhere).
        east_mps, north_mps: the air's velocity components at 10 m (P x T, or 1 x T without
            places), positive towards the east / north.
    """

    source: str
    times: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    east_mps: np.ndarray
    north_mps: np.ndarray

    @property
    def placed(self) -> bool:
        return self.lat_deg.size > 0

    def window(self, tz: dt.tzinfo | None = None) -> tuple[dt.datetime, dt.datetime]:
        """First and last hour of the forecast (aware, in ``tz`` or UTC)."""
        first, last = (dt.datetime.fromtimestamp(float(t), dt.UTC) for t in
                       (self.times[0], self.times[-1]))
        return first.astimezone(tz or dt.UTC), last.astimezone(tz or dt.UTC)

    def check_hours(self, begin: dt.datetime, end: dt.datetime) -> None:
        """Refuse a ride from ``begin`` to ``end`` (aware) outside the forecast's hours."""
        first, last = self.window(begin.tzinfo)
        if begin.timestamp() < self.times[0] - 1e-6 or end.timestamp() > self.times[-1] + 1e-6:
            # checked first at the start alone (the finish not yet known): say so, not "to"
            ride = (f"the ride starting {begin:%Y-%m-%d %H:%M}" if end == begin else
                    f"the ride {begin:%Y-%m-%d %H:%M} to {end:%Y-%m-%d %H:%M}")
            raise InputError(
                f"ride_day.wind {self.source}: the forecast covers {first:%Y-%m-%d %H:%M} to "
                f"{last:%Y-%m-%d %H:%M} ({begin:%z}), {ride}: it does not cover the ride's "
                "hours")

    def check_place(self, lat_deg: np.ndarray, lon_deg: np.ndarray,
                    distance_m: np.ndarray) -> None:
        """Refuse a route with a point farther than ``MAX_PLACE_DISTANCE_M`` from every place."""
        if not self.placed:
            return
        near = self._distances(lat_deg, lon_deg).min(axis=0)
        worst = int(np.argmax(near))
        if near[worst] > MAX_PLACE_DISTANCE_M:
            raise InputError(
                f"ride_day.wind {self.source}: km {distance_m[worst] / 1000:.1f} of the route is "
                f"{near[worst] / 1000:.0f} km from the nearest forecast place (at most "
                f"{MAX_PLACE_DISTANCE_M / 1000:.0f} km): it does not cover the ride's place")

    def _distances(self, lat_deg: np.ndarray, lon_deg: np.ndarray) -> np.ndarray:
        return np.array([_distance_m(np.asarray(lat_deg), np.asarray(lon_deg), float(a), float(b))
                         for a, b in zip(self.lat_deg, self.lon_deg, strict=True)])

    def at(self, lat_deg: np.ndarray | None, lon_deg: np.ndarray | None,
           epoch_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The wind at rider height (east, north components, m/s) at each (position, moment);
        positions may be None for a forecast without places."""
        t = np.asarray(epoch_s, dtype=float)
        east_p = np.array([np.interp(t, self.times, row) for row in self.east_mps])
        north_p = np.array([np.interp(t, self.times, row) for row in self.north_mps])
        if self.placed and lat_deg is not None and lon_deg is not None:
            d = np.maximum(self._distances(lat_deg, lon_deg), 1.0)
            w = 1.0 / d**2
            w /= w.sum(axis=0)
        else:
            w = np.full((east_p.shape[0], t.size), 1.0 / east_p.shape[0])
        return (HEIGHT_FACTOR * np.sum(w * east_p, axis=0),
                HEIGHT_FACTOR * np.sum(w * north_p, axis=0))


def components(speed_mps: np.ndarray, from_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """East and north components of a wind of ``speed_mps`` blowing FROM ``from_deg``."""
    rad = np.radians(from_deg)
    return -speed_mps * np.sin(rad), -speed_mps * np.cos(rad)


def speed_and_from(east_mps: np.ndarray, north_mps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed (m/s) and the direction the wind blows from (deg, [0, 360)) of its components."""
    east, north = np.asarray(east_mps, float), np.asarray(north_mps, float)
    return np.hypot(east, north), np.degrees(np.arctan2(-east, -north)) % 360.0


def _parse_time(text: str, tz: dt.tzinfo, source: str) -> float:
    try:
        t = dt.datetime.fromisoformat(str(text).strip().replace("Z", "+00:00"))
    except ValueError:
        raise InputError(f"ride_day.wind {source}: time {text!r} is not ISO 8601") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=tz)
    return t.timestamp()


def _speed_factor(unit: str, source: str) -> float:
    factor = _SPEED_UNITS.get(unit.strip().lower().replace(" ", ""))
    if factor is None:
        raise InputError(f"ride_day.wind {source}: wind speed unit {unit!r} unknown "
                         f"(use one of {', '.join(sorted(_SPEED_UNITS))})")
    return factor


def _series(source: str, times: list[float], speed: list, direction: list
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(times, dtype=float)
    try:
        v, d = np.asarray(speed, dtype=float), np.asarray(direction, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"ride_day.wind {source}: wind speed and direction must be "
                         "numbers") from None
    if not t.size == v.size == d.size or t.size < 2:
        raise InputError(f"ride_day.wind {source}: needs two or more hours, with one wind "
                         "speed and direction per hour")
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(d))):
        raise InputError(f"ride_day.wind {source}: missing wind values (null) in the forecast")
    if np.any(v < 0.0) or np.any(v > 80.0):
        raise InputError(f"ride_day.wind {source}: wind speeds must lie in 0-80 m/s")
    if np.any(np.diff(t) <= 0.0):
        raise InputError(f"ride_day.wind {source}: the times must increase")
    return t, v, d


def _open_meteo(obj: dict, source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    try:
        hourly, units = obj["hourly"], obj.get("hourly_units", {})
        times, speed, direction = (hourly["time"], hourly["wind_speed_10m"],
                                   hourly["wind_direction_10m"])
    except (KeyError, TypeError):
        raise InputError(f"ride_day.wind {source}: not Open-Meteo hourly JSON (needs hourly.time, "
                         "hourly.wind_speed_10m and hourly.wind_direction_10m)") from None
    factor = _speed_factor(str(units.get("wind_speed_10m", "km/h")), source)
    if str(units.get("wind_direction_10m", "°")).strip() not in ("°", "deg", "degrees"):
        raise InputError(f"ride_day.wind {source}: wind_direction_10m must be in degrees")
    if str(units.get("time", "iso8601")) != "iso8601":
        raise InputError(f"ride_day.wind {source}: hourly.time must be iso8601 (not unixtime)")
    offset = dt.timezone(dt.timedelta(seconds=int(obj.get("utc_offset_seconds", 0))))
    t, v, d = _series(source, [_parse_time(x, offset, source) for x in times], speed, direction)
    try:
        lat, lon = float(obj["latitude"]), float(obj["longitude"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"ride_day.wind {source}: the forecast has no latitude / "
                         "longitude") from None
    return t, v * factor, d, lat, lon


def read_forecast(path: str | Path, local_zone: str | None = None) -> WindForecast:
    """Read ``--wind FILE`` (see the module docstring); ``local_zone`` (IANA name) reads the
    CSV's times without an offset (default UTC).

    Raises:
        InputError: unreadable, or not one of the formats.
    """
    p = Path(path)
    source = p.name
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"ride_day.wind {path}: cannot read it ({exc.strerror})") from None
    if not text.strip():
        raise InputError(f"ride_day.wind {source}: an empty file")
    # (a tuple, not the string "[{": the empty string is in every string)
    if p.suffix.lower() == ".json" or text.lstrip()[:1] in ("[", "{"):
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"ride_day.wind {source}: not JSON ({exc.msg}, line "
                             f"{exc.lineno})") from None
        series = [_open_meteo(o, source) for o in (obj if isinstance(obj, list) else [obj])]
        if not series:
            raise InputError(f"ride_day.wind {source}: an empty list")
        return _stack(source, series)
    return _read_csv(source, text, ZoneInfo(local_zone) if local_zone else dt.UTC)


def _stack(source: str, series: list) -> WindForecast:
    t0 = series[0][0]
    if any(s[0].shape != t0.shape or np.any(s[0] != t0) for s in series):
        raise InputError(f"ride_day.wind {source}: the places must share the same hours")
    east, north = zip(*(components(s[1], s[2]) for s in series), strict=True)
    return WindForecast(source, t0, np.array([s[3] for s in series]),
                        np.array([s[4] for s in series]), np.array(east), np.array(north))


def _read_csv(source: str, text: str, tz: dt.tzinfo) -> WindForecast:
    rows = list(csv.DictReader(line for line in text.splitlines()
                               if line.strip() and not line.lstrip().startswith("#")))
    cols = set(rows[0]) if rows else set()
    speed_col = next((c for c in ("wind_speed_mps", "wind_speed_kmh") if c in cols), None)
    if not rows or "time" not in cols or speed_col is None or "wind_from_deg" not in cols:
        raise InputError(f"ride_day.wind {source}: a CSV needs the columns time, "
                         "wind_speed_mps (or "
                         "wind_speed_kmh) and wind_from_deg (optionally lat_deg, lon_deg)")
    factor = 1.0 if speed_col == "wind_speed_mps" else 1 / 3.6
    placed = {"lat_deg", "lon_deg"} <= cols
    groups: dict[tuple[float, float], list[dict]] = {}
    for r in rows:
        try:
            key = (float(r["lat_deg"]), float(r["lon_deg"])) if placed else (math.nan, math.nan)
        except (TypeError, ValueError):
            raise InputError(f"ride_day.wind {source}: lat_deg / lon_deg must be numbers") from None
        groups.setdefault(key, []).append(r)
    series = []
    for (lat, lon), rs in groups.items():
        try:
            speed = [float(r[speed_col]) * factor for r in rs]
            direction = [float(r["wind_from_deg"]) for r in rs]
        except (TypeError, ValueError):
            raise InputError(f"ride_day.wind {source}: wind values must be numbers") from None
        t, v, d = _series(source, [_parse_time(r["time"], tz, source) for r in rs], speed,
                          direction)
        series.append((t, v, d, lat, lon))
    fc = _stack(source, series)
    if not placed:
        fc = WindForecast(source, fc.times, np.empty(0), np.empty(0), fc.east_mps, fc.north_mps)
    return fc
