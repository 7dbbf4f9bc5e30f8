"""The warnings for riding in the dark: one statement per stretch of the ride between sunset
and sunrise, its minutes between the right instants, its clock times in the route's zone,
whatever offset the start was given in."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from zoneinfo import ZoneInfo

import numpy as np
import pytest
from astral import Observer
from astral.sun import sunrise, sunset
from tests.export.test_cues import synthetic_plan

from ebike_ocp.day import daylight_at, parse_start_spec, resolve_start
from ebike_ocp.export.cues import CueSheet
from ebike_ocp.plan.plan import Plan

MARIN = (38.006192, -122.550926)  # the bundled century's start (Mill Valley, California)
LA = "America/Los_Angeles"


def sun(event, day: str) -> dt.datetime:
    """Sunrise or sunset at MARIN on a local date, from astral directly, in Pacific time."""
    return event(Observer(*MARIN), dt.date.fromisoformat(day), tzinfo=ZoneInfo(LA))


def plan_of(travel_s: float, length_m: float = 16000.0) -> Plan:
    """A flat plan at MARIN of ``travel_s`` s (constant speed), with positions."""
    plan = synthetic_plan([(length_m, 0.0)], v_mps=length_m / travel_s)
    n = len(plan.table)
    plan.table["lat_deg"] = np.full(n, MARIN[0])
    plan.table["lon_deg"] = np.full(n, MARIN[1])
    return plan


def sheet_at(start: str, travel_s: float) -> CueSheet:
    return CueSheet.from_plan(plan_of(travel_s), start=start, climb_gain_m=None)


def minutes(a: dt.datetime, b: dt.datetime) -> int:
    return round(abs((a - b).total_seconds()) / 60.0)


def span_text(m: int) -> str:
    return f"{m} min" if m < 60 else f"{m // 60} h" + (f" {m % 60} min" if m % 60 else "")


def test_a_start_after_sunset_is_all_in_the_dark_once() -> None:
    """`optimize mt-tam-climb --start 2027-05-10T22:30` (a 29.5 min ride) said "ends 29 min
    after sunset (20:09)": the ride's duration, measured from a sunset clamped to the start."""
    sheet = sheet_at("2027-05-10T22:30", 1770.0)
    day = sheet.daylight
    assert day is not None and day.sunset is not None and sheet.start is not None
    notes = sheet.warnings()
    assert len(notes) == 1, notes
    after = minutes(sheet.start.time, day.sunset)  # 22:30 - 20:09:17
    assert after == 141
    assert notes[0].startswith(f"dark: the whole ride is in the dark: it starts "
                               f"{span_text(after)} after sunset (20:09)")
    dawn = sun(sunrise, "2027-05-11")  # the next morning's
    before = minutes(dawn, sheet.start.at(1770.0))
    assert notes[0].endswith(f" and ends {span_text(before)} before sunrise ({dawn:%H:%M})")
    assert "29 min" not in notes[0]


@pytest.mark.parametrize("start", ["2027-05-10T07:30+02:00", "2027-05-10T07:30Z"])
def test_a_start_given_in_another_offset_reads_the_sun_in_the_routes_zone(start: str) -> None:
    """07:30+02:00 is 22:30 the evening before in California (07:30Z 00:30): one warning, the
    whole ride in the dark, sunset and sunrise in Pacific time and named so, not a "before
    sunrise (15:05)" and an "after sunset (05:08)" read in +02:00 at once."""
    sheet = sheet_at(start, 1770.0)
    day, ride = sheet.daylight, sheet.start
    assert day is not None and ride is not None and day.zone == LA
    local = ride.time.astimezone(ZoneInfo(LA))
    assert day.sunset == sun(sunset, local.date().isoformat())  # that local day's
    dusk, dawn = sun(sunset, "2027-05-09"), sun(sunrise, "2027-05-10")
    notes = sheet.warnings()
    assert len(notes) == 1, notes
    assert notes[0] == (f"dark: the whole ride is in the dark: it starts "
                        f"{span_text(minutes(ride.time, dusk))} after sunset ({dusk:%H:%M} {LA})"
                        f" and ends {span_text(minutes(dawn, ride.at(1770.0)))} before sunrise "
                        f"({dawn:%H:%M} {LA})")
    assert "15:05" not in notes[0] and "05:08" not in notes[0]
    assert day.summary()["sunset"].endswith("-07:00")


def test_a_ride_into_the_night_counts_from_sunset_to_its_end() -> None:
    sheet = sheet_at("2027-05-10T19:50", 1770.0)  # sunset 20:09:17, finish 20:19:30
    day, ride = sheet.daylight, sheet.start
    assert day is not None and day.sunset is not None and ride is not None
    notes = sheet.warnings()
    assert len(notes) == 1, notes
    m = minutes(ride.at(1770.0), day.sunset)
    assert m == 10
    assert notes[0].startswith(f"dark: ends {m} min after sunset (20:09); darkness begins in "
                               "section ")
    km = 16.0 * (day.sunset - ride.time).total_seconds() / 1770.0
    assert f"at km {km:.1f}" in notes[0]


def test_a_start_before_sunrise_counts_to_sunrise() -> None:
    sheet = sheet_at("2027-05-10T05:50", 1770.0)  # sunrise 06:05:09
    day, ride = sheet.daylight, sheet.start
    assert day is not None and day.sunrise is not None and ride is not None
    notes = sheet.warnings()
    assert len(notes) == 1, notes
    assert notes[0].startswith(f"dark: starts {minutes(day.sunrise, ride.time)} min before "
                               f"sunrise ({day.sunrise:%H:%M}); daylight from section ")


def test_a_ride_across_midnight_is_one_dark_stretch() -> None:
    sheet = sheet_at("2027-05-10T23:45", 1800.0)
    notes = sheet.warnings()
    assert len(notes) == 1 and "the whole ride is in the dark" in notes[0], notes
    dusk, dawn = sun(sunset, "2027-05-10"), sun(sunrise, "2027-05-11")
    assert f"after sunset ({dusk:%H:%M})" in notes[0]
    assert f"before sunrise ({dawn:%H:%M})" in notes[0]


def test_a_ride_through_a_night_names_both_ends() -> None:
    """18:00 to 08:00 the next day: daylight, the night (sunset to sunrise), daylight."""
    sheet = sheet_at("2027-05-10T18:00", 14 * 3600.0)
    notes = sheet.warnings()
    assert len(notes) == 1, notes
    dusk, dawn = sun(sunset, "2027-05-10"), sun(sunrise, "2027-05-11")
    assert notes[0].startswith(f"dark: {span_text(minutes(dawn, dusk))} in the dark, from sunset"
                               f" ({dusk:%H:%M}) to sunrise ({dawn:%H:%M}): darkness begins in "
                               "section ")
    assert "daylight from section " in notes[0]
    assert sheet_at("2027-05-10T12:00", 1800.0).warnings() == []


def test_a_night_across_the_fall_back_counts_its_real_hours() -> None:
    """The night of 2027-11-06/07 in California is an hour longer than its clock readings:
    the dark stretch is the instants' difference, sunset PDT to sunrise PST."""
    start = resolve_start(parse_start_spec("2027-11-06T16:00"), MARIN)
    day = daylight_at(*MARIN, start)
    (span,) = day.dark_spans(start, 20 * 3600.0)
    assert span.sunset is not None and span.sunrise is not None
    assert span.sunset.utcoffset() == dt.timedelta(hours=-7)
    assert span.sunrise.utcoffset() == dt.timedelta(hours=-8)
    wall = (span.sunrise.replace(tzinfo=None) - span.sunset.replace(tzinfo=None)).total_seconds()
    assert span.end_s - span.begin_s == pytest.approx(wall + 3600.0, abs=1e-6)
    assert span.begin_s == pytest.approx((span.sunset - start.time).total_seconds() + 0.0)


def test_polar_night_is_dark_all_ride_and_polar_day_never() -> None:
    svalbard = (78.2, 15.6)
    night = resolve_start(parse_start_spec("2027-12-21T12:00+01:00"), None)
    (span,) = daylight_at(*svalbard, night).dark_spans(night, 3600.0)
    assert (span.begin_s, span.end_s, span.sunset, span.sunrise) == (0.0, 3600.0, None, None)
    day = resolve_start(parse_start_spec("2027-06-21T23:00+01:00"), None)
    assert daylight_at(*svalbard, day).dark_spans(day, 3 * 3600.0) == []


def test_gpx_and_fit_times_across_the_fall_back_are_real_time(tmp_path: Path) -> None:
    """A 2 h ride from 00:30 PDT on 2027-11-07 ends at 01:30 PST: the GPX track's and the FIT
    course's last stamps are 2 h after their first, not 3 h (the clock reading plus 2 h)."""
    import gpxpy
    from tests.export.test_decode import fit_messages

    from ebike_ocp.export.fit import course_fit
    from ebike_ocp.export.gpx import plan_gpx

    sheet = sheet_at("2027-11-07T00:30", 7200.0)
    points = gpxpy.parse(plan_gpx(sheet)).tracks[0].segments[0].points
    assert points[0].time is not None and points[-1].time is not None
    assert (points[-1].time - points[0].time).total_seconds() == pytest.approx(7200.0, abs=1.0)
    assert points[-1].time.astimezone(dt.UTC) == dt.datetime(2027, 11, 7, 9, 30, tzinfo=dt.UTC)
    path = tmp_path / "course.fit"
    path.write_bytes(course_fit(sheet))
    rec = fit_messages(path)["record"]
    assert (rec[-1]["timestamp"] - rec[0]["timestamp"]).total_seconds() == pytest.approx(
        7200.0, abs=1.0)
