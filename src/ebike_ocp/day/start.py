"""``--start``: a clock time, a date and clock time, or either with a UTC offset, resolved to
an aware datetime in the time zone of the route's start.

Accepted (local time at the route's start unless an offset is given):

* ``07:30``: today's date *in the route's time zone*, 07:30 there (the form of earlier
  versions, which meant 07:30 UTC);
* ``2027-05-10T07:30`` (or ``...T07:30:15``, or a space for the ``T``);
* ``2027-05-10T07:30+02:00`` / ``...Z``: an explicit UTC offset, kept as given.

The time zone is found offline from the start position with ``timezonefinder`` (its polygons
ship in the package; no network). A route without positions has no zone: a local time there is
refused, an explicit offset is accepted. A local time the clocks skip (put forward) or pass
twice (put back) is refused: the offset says which moment is meant.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import functools
import re
from dataclasses import dataclass
from zoneinfo import ZoneInfo

from ebike_ocp.errors import InputError

_CLOCK = r"([01]?\d|2[0-3]):([0-5]\d)(?::([0-5]\d))?"
_FORM = re.compile(
    rf"^(?:(\d{{4}})-(\d{{2}})-(\d{{2}})[T ])?{_CLOCK}(Z|[+-](?:[01]\d|2[0-3]):?[0-5]\d)?$")

START_FORMS = "HH:MM, YYYY-MM-DDTHH:MM or either with an offset (+02:00, Z)"


@dataclass(frozen=True)
class StartSpec:
    """A parsed ``--start``, not yet placed in a time zone.

    Attributes:
        date: the calendar date, or None (today in the route's zone).
        clock: the time of day.
        offset: the UTC offset given, or None (the route's zone).
        text: the option as written.
    """

    date: dt.date | None
    clock: dt.time
    offset: dt.timezone | None
    text: str


def _offset(text: str | None) -> dt.timezone | None:
    if text is None:
        return None
    if text == "Z":
        return dt.UTC
    sign = -1 if text[0] == "-" else 1
    digits = text[1:].replace(":", "")
    return dt.timezone(sign * dt.timedelta(hours=int(digits[:2]), minutes=int(digits[2:])))


def parse_start_spec(text: str) -> StartSpec:
    """Parse ``--start`` (see the module docstring).

    Raises:
        InputError: not one of the accepted forms, or not a calendar date.
    """
    m = _FORM.match(text.strip())
    if m is None:
        raise InputError.bad_value("ride_day.start", text,
                                   f"must be {START_FORMS} (24-hour clock)")
    year, month, day, hour, minute, second, offset = m.groups()
    date = None
    if year is not None:
        try:
            date = dt.date(int(year), int(month), int(day))
        except ValueError as exc:
            raise InputError(f"ride_day.start {text!r}: not a date ({exc})") from None
    clock = dt.time(int(hour), int(minute), int(second or 0))
    return StartSpec(date=date, clock=clock, offset=_offset(offset), text=text)


@functools.cache
def _finder():
    from timezonefinder import TimezoneFinder  # loads its polygon index (~50 ms)

    return TimezoneFinder()  # reads its files lazily (in_memory=True costs ~2.4 s)


def zone_at(lat_deg: float, lon_deg: float) -> str | None:
    """IANA time-zone name at a position (WGS84 degrees), offline; None out at sea."""
    return _finder().timezone_at(lat=float(lat_deg), lng=float(lon_deg))


def _offset_name(offset: dt.timedelta) -> str:
    minutes = round(offset.total_seconds() / 60)
    sign = "-" if minutes < 0 else "+"
    return f"UTC{sign}{abs(minutes) // 60:02d}:{abs(minutes) % 60:02d}"


@dataclass(frozen=True)
class RideStart:
    """The start of the ride: an aware datetime and the zone its clock times are read in.

    Attributes:
        time: the start, timezone-aware.
        zone: IANA zone name (``America/Los_Angeles``) or a fixed offset (``UTC+02:00``).
        note: how the zone was found (for the output and summary.json).
    """

    time: dt.datetime
    zone: str
    note: str

    def at(self, elapsed_s: float) -> dt.datetime:
        """The clock time ``elapsed_s`` s after the start, in the start's zone (aware).

        Counted on the instant (in UTC), not on the wall clock: Python adds a timedelta to a
        zoned datetime's clock reading and drops its ``fold``, which put 01:30-08:00 back at
        01:30-07:00 and a ride across a change of the clocks an hour off."""
        later = self.time.astimezone(dt.UTC) + dt.timedelta(seconds=float(elapsed_s))
        return later.astimezone(self.time.tzinfo)

    def iso(self, elapsed_s: float = 0.0) -> str:
        """ISO 8601 with the offset, to the nearest second (``2027-05-10T07:30:00-07:00``)."""
        return self.at(round(elapsed_s)).replace(microsecond=0).isoformat()

    @property
    def seconds_after_midnight(self) -> int:
        """Local clock time of the start, s after local midnight."""
        t = self.time
        return t.hour * 3600 + t.minute * 60 + t.second

    def summary(self, travel_time_s: float) -> dict[str, str]:
        """summary.json's ``start_time``, ``finish_time`` (ISO 8601 with offset), ``time_zone``
        and ``time_zone_source``."""
        return {"start_time": self.iso(), "finish_time": self.iso(travel_time_s),
                "time_zone": self.zone, "time_zone_source": self.note}

    @classmethod
    def from_summary(cls, summary: dict) -> RideStart | None:
        """The start a summary.json recorded (``start_time``, ``time_zone``), or None."""
        text = summary.get("start_time")
        if not isinstance(text, str):
            return None
        try:
            t = dt.datetime.fromisoformat(text)
        except ValueError:
            raise InputError(f"summary.json: start_time {text!r} is not ISO 8601") from None
        if t.tzinfo is None:
            raise InputError(f"summary.json: start_time {text!r} has no UTC offset")
        zone = str(summary.get("time_zone") or _offset_name(t.utcoffset() or dt.timedelta()))
        with contextlib.suppress(KeyError, ValueError):  # a fixed offset: keep the one written
            t = t.astimezone(ZoneInfo(zone))
        return cls(time=t, zone=zone, note=str(summary.get("time_zone_source", "summary.json")))


def resolve_start(spec: StartSpec, position: tuple[float, float] | None,
                  today: dt.date | None = None) -> RideStart:
    """Place a parsed ``--start`` at the route's start ``position`` (lat, lon degrees, or None
    for a route without positions); ``today`` (default: the date now in that zone) dates a
    bare ``HH:MM``.

    Raises:
        InputError: a local time on a route without positions (no zone to read it in), one
            that does not exist there (the clocks are put forward) or one that happens twice
            (the clocks are put back: the offset tells which).
    """
    zone = zone_at(*position) if position is not None else None
    tz = ZoneInfo(zone) if zone is not None else None
    if spec.offset is not None:
        day = spec.date or today or dt.datetime.now(spec.offset).date()
        t = dt.datetime.combine(day, spec.clock, tzinfo=spec.offset)
        if tz is not None and t.astimezone(tz).utcoffset() == t.utcoffset():
            return RideStart(t.astimezone(tz), zone or "", "offset given; the start position's "
                             "zone has that offset then")
        return RideStart(t, _offset_name(t.utcoffset() or dt.timedelta()), "offset given")
    if tz is None:
        why = "has no positions" if position is None else "starts where no time zone is known"
        raise InputError(f"ride_day.start {spec.text!r}: the route {why}; give the UTC offset "
                         "(for example 2027-05-10T07:30+02:00)")
    day = spec.date or today or dt.datetime.now(tz).date()
    t = dt.datetime.combine(day, spec.clock, tzinfo=tz)
    if t.astimezone(dt.UTC).astimezone(tz).replace(tzinfo=None) != t.replace(tzinfo=None):
        raise InputError(f"ride_day.start {spec.text!r}: that clock time does not exist in {zone} "
                         f"on {day} (the clocks are put forward)")
    later = t.replace(fold=1)
    if later.utcoffset() != t.utcoffset():  # the hour the clocks are put back: read twice
        raise InputError(
            f"ride_day.start {spec.text!r}: that clock time happens twice in {zone} on {day} "
            f"(the clocks are put back); give the offset: {t.isoformat(timespec='minutes')} "
            f"({t.tzname()}) or {later.isoformat(timespec='minutes')} ({later.tzname()})")
    return RideStart(t, zone or "", "from the start position (timezonefinder)")


def start_at(text: str, position: tuple[float, float] | None,
             today: dt.date | None = None) -> RideStart:
    """``--start`` as written, placed at the route's start ``position`` (or None for a route or
    plan without positions): :func:`parse_start_spec` then :func:`resolve_start`, the one rule
    of every command that takes ``--start``.

    Raises:
        InputError: a bad form, a local time without a zone to read it in, or one that does
            not exist there.
    """
    return resolve_start(parse_start_spec(text), position, today)
