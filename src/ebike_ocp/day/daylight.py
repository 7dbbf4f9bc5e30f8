"""Sunrise and sunset at the route on the ride's day (``astral``, NOAA's solar equations), and
the stretches of the planned ride that lie in the dark.

Sunrise and sunset are the moments the sun's upper limb touches the horizon with standard
refraction (astral's default, depression 0.833 deg). Civil twilight follows sunset by some
30 min at mid latitudes; the warnings use sunset itself, the conservative choice for lights.

Everything is read in the time zone of the route's start position (found offline, as for a
local ``--start``), whatever offset the start was given in: a start given as
``2027-05-10T07:30+02:00`` in California is 22:30 there the evening before, and its sun is
that evening's. Durations are taken between instants (in UTC), never between wall-clock
readings, so a night across a change of the clocks counts its real hours.
"""

from __future__ import annotations

import contextlib
import datetime as dt
from dataclasses import dataclass
from zoneinfo import ZoneInfo

from astral import Observer
from astral.sun import elevation, noon, sunrise, sunset

from ebike_ocp.day.start import RideStart, zone_at

_DAY = dt.timedelta(days=1)


@dataclass(frozen=True)
class DarkSpan:
    """A stretch of the ride between sunset and sunrise.

    Attributes:
        begin_s, end_s: its ends, s from the start, within the ride (0 .. travel time).
        sunset: the sunset it follows (local, aware), or None (it began in a polar night).
        sunrise: the sunrise that ends it (local, aware), or None (none within a day of the
            ride's end: a polar night).
    """

    begin_s: float
    end_s: float
    sunset: dt.datetime | None
    sunrise: dt.datetime | None


def _sun_events(obs: Observer, day: dt.date, tz: dt.tzinfo) -> list[tuple[dt.datetime, bool]]:
    """(time, is sunrise) of the sun crossing the horizon on the local date ``day``."""
    out = []
    for event, rising in ((sunrise, True), (sunset, False)):
        with contextlib.suppress(ValueError):  # it does not cross that way on that date
            out.append((event(obs, date=day, tzinfo=tz), rising))
    return out


@dataclass(frozen=True)
class Daylight:
    """The sun on the ride's day at the route's start.

    Attributes:
        sunrise, sunset: local aware datetimes, or None on a day the sun does not rise or set
            (``polar`` says which).
        polar: None, 'polar day' (the sun never sets) or 'polar night' (it never rises).
        lat_deg, lon_deg: the route's start, where the sun is reckoned.
        tz: the time zone of the route's start (sunrise and sunset are read in it).
        zone: its name (``America/Los_Angeles``, or the start's fixed offset out at sea).
    """

    sunrise: dt.datetime | None
    sunset: dt.datetime | None
    polar: str | None
    lat_deg: float
    lon_deg: float
    tz: dt.tzinfo
    zone: str

    def local_date(self, start: RideStart) -> dt.date:
        """The ride's start date at the route (in :attr:`tz`)."""
        return start.time.astimezone(self.tz).date()

    def dark_spans(self, start: RideStart, travel_time_s: float) -> list[DarkSpan]:
        """The stretches of a ride of ``travel_time_s`` from ``start`` in the dark, in order
        (none for a ride in daylight): from the sun's crossings on each local date from the day
        before the start to the day after the finish, so a ride across midnight, a night or a
        change of the clocks is cut where the sun sets and rises."""
        obs = Observer(latitude=self.lat_deg, longitude=self.lon_deg)
        t0 = start.time.astimezone(dt.UTC)
        t1 = t0 + dt.timedelta(seconds=float(travel_time_s))
        day, last = t0.astimezone(self.tz).date() - _DAY, t1.astimezone(self.tz).date() + _DAY
        events: list[tuple[dt.datetime, bool]] = []
        while day <= last:
            events += _sun_events(obs, day, self.tz)
            day += _DAY
        events.sort(key=lambda e: e[0].astimezone(dt.UTC))
        if events:  # dark before a sunrise, light before a sunset
            dark = events[0][1]
        else:  # no crossing for days: the polar day or night of the start date
            local = t0.astimezone(self.tz).date()
            dark = elevation(obs, noon(obs, date=local, tzinfo=self.tz)) <= 0.0
        raw: list[tuple[dt.datetime | None, dt.datetime | None]] = []
        since: dt.datetime | None = None  # the sunset the current dark began with
        for when, rising in events:
            if rising and dark:
                raw.append((since, when))
                dark = False
            elif not rising and not dark:
                since, dark = when, True
        if dark:
            raw.append((since, None))
        spans = []
        for set_, rise in raw:
            begin = 0.0 if set_ is None else max(0.0, (set_ - t0).total_seconds())
            end = (float(travel_time_s) if rise is None
                   else min(float(travel_time_s), (rise - t0).total_seconds()))
            if end > begin:
                spans.append(DarkSpan(begin, end, set_, rise))
        return spans

    def summary(self) -> dict[str, str | None]:
        """summary.json's ``sunrise`` and ``sunset`` (ISO 8601, local, to the second)."""
        out: dict[str, str | None] = {
            "sunrise": self.sunrise.replace(microsecond=0).isoformat() if self.sunrise else None,
            "sunset": self.sunset.replace(microsecond=0).isoformat() if self.sunset else None,
        }
        if self.polar is not None:
            out["polar"] = self.polar
        return out


def route_zone(lat_deg: float, lon_deg: float, start: RideStart) -> tuple[dt.tzinfo, str]:
    """The time zone of the route's start and its name: the start's own if it is a named zone
    (found at that position), else the one found there (a start given with another offset),
    else, out at sea, the start's fixed offset."""
    tz = start.time.tzinfo
    if isinstance(tz, ZoneInfo):
        return tz, tz.key
    name = zone_at(lat_deg, lon_deg)
    if name is not None:
        return ZoneInfo(name), name
    assert tz is not None  # a RideStart is aware
    return tz, start.zone


def daylight_at(lat_deg: float, lon_deg: float, start: RideStart) -> Daylight:
    """Sunrise and sunset at (lat, lon) on the local date of ``start`` there, in the zone of
    that position (:func:`route_zone`)."""
    lat, lon = float(lat_deg), float(lon_deg)
    tz, zone = route_zone(lat, lon, start)
    obs = Observer(latitude=lat, longitude=lon)
    day = start.time.astimezone(tz).date()
    try:
        rise, set_ = sunrise(obs, date=day, tzinfo=tz), sunset(obs, date=day, tzinfo=tz)
    except ValueError:  # the sun does not cross the horizon that day
        up = elevation(obs, noon(obs, date=day, tzinfo=tz)) > 0.0
        return Daylight(None, None, "polar day" if up else "polar night", lat, lon, tz, zone)
    return Daylight(rise, set_, None, lat, lon, tz, zone)
