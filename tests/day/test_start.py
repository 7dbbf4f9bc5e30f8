"""--start: dated, in the route's time zone (found offline from the start position), with an
explicit offset, or a bare HH:MM of today there; sunrise and sunset on that day."""

from __future__ import annotations

import datetime as dt
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebike_ocp.day import daylight_at, parse_start_spec, resolve_start, zone_at
from ebike_ocp.errors import InputError

MARIN = (38.006192, -122.550926)  # the bundled century's start (Mill Valley, California)
BERN = (46.948, 7.447)


def test_zone_is_found_from_the_position() -> None:
    assert zone_at(*MARIN) == "America/Los_Angeles"
    assert zone_at(*BERN) == "Europe/Zurich"
    assert zone_at(0.0, -140.0) in (None, "Etc/GMT+9")  # the open Pacific has no land zone


def test_dated_start_is_local_time_at_the_start_with_its_offset() -> None:
    start = resolve_start(parse_start_spec("2027-05-10T07:30"), MARIN)
    s = start.summary(3 * 3600 + 61.4)
    assert s["start_time"] == "2027-05-10T07:30:00-07:00"  # PDT in May
    assert s["finish_time"] == "2027-05-10T10:31:01-07:00"
    assert s["time_zone"] == "America/Los_Angeles"
    winter = resolve_start(parse_start_spec("2027-01-10 07:30"), MARIN)
    assert winter.iso() == "2027-01-10T07:30:00-08:00"  # PST in January


def test_explicit_offset_is_kept_and_named_when_it_is_the_zones() -> None:
    start = resolve_start(parse_start_spec("2027-05-10T07:30+02:00"), MARIN)
    assert start.iso() == "2027-05-10T07:30:00+02:00" and start.zone == "UTC+02:00"
    swiss = resolve_start(parse_start_spec("2027-05-10T07:30+02:00"), BERN)
    assert swiss.zone == "Europe/Zurich" and swiss.iso() == "2027-05-10T07:30:00+02:00"
    utc = resolve_start(parse_start_spec("2027-05-10T07:30Z"), None)
    assert utc.iso() == "2027-05-10T07:30:00+00:00"


def test_bare_clock_time_is_today_in_the_routes_zone() -> None:
    start = resolve_start(parse_start_spec("07:30"), MARIN, today=dt.date(2027, 8, 1))
    assert start.iso() == "2027-08-01T07:30:00-07:00"
    now = resolve_start(parse_start_spec("7:05"), MARIN)
    zone_today = dt.datetime.now(start.time.tzinfo).date()
    assert now.time.date() == zone_today and now.seconds_after_midnight == 7 * 3600 + 300


@pytest.mark.parametrize("text", ["7:30x", "24:00", "07:60", "", "0730", "noon",
                                  "2027-13-01T07:30", "2027-02-30T07:30", "2027-05-10",
                                  "2027-05-10T07:30+25:00", "2027-05-10T07:30 PDT"])
def test_bad_starts_are_refused(text: str) -> None:
    with pytest.raises(InputError, match=r"ride_day\.start"):
        parse_start_spec(text)


def test_local_time_needs_a_zone_and_must_exist_there() -> None:
    with pytest.raises(InputError, match=r"no positions.*offset"):
        resolve_start(parse_start_spec("2027-05-10T07:30"), None)
    # 02:30 on the morning the clocks go forward (2027-03-14 in California) never happens
    with pytest.raises(InputError, match="does not exist"):
        resolve_start(parse_start_spec("2027-03-14T02:30"), MARIN)


def test_a_local_time_the_clocks_pass_twice_is_refused() -> None:
    """01:30 on 2027-11-07 in California happens at -07:00 and again at -08:00: refused (as
    the hour that never happens is), the message giving both offsets to choose from; with an
    offset either is taken, and the minutes either side of the repeated hour are not refused."""
    with pytest.raises(InputError) as err:
        resolve_start(parse_start_spec("2027-11-07T01:30"), MARIN)
    text = str(err.value)
    assert "happens twice" in text and "\n" not in text
    assert "2027-11-07T01:30-07:00 (PDT) or 2027-11-07T01:30-08:00 (PST)" in text
    with pytest.raises(InputError, match="happens twice"):
        resolve_start(parse_start_spec("01:00"), MARIN, today=dt.date(2027, 11, 7))
    for offset in ("-07:00", "-08:00"):
        start = resolve_start(parse_start_spec(f"2027-11-07T01:30{offset}"), MARIN)
        assert start.zone == "America/Los_Angeles" and start.iso().endswith(offset)
    assert resolve_start(parse_start_spec("2027-11-07T00:59"), MARIN).iso().endswith("-07:00")
    assert resolve_start(parse_start_spec("2027-11-07T02:00"), MARIN).iso().endswith("-08:00")
    with pytest.raises(InputError, match="happens twice"):  # Europe's fall-back is at 03:00
        resolve_start(parse_start_spec("2027-10-31T02:30"), BERN)


def test_clock_times_across_the_fall_back_count_real_time() -> None:
    """00:30 PDT plus 2 h is 01:30 PST (the clocks went back at 02:00 PDT), not 02:30 PST."""
    start = resolve_start(parse_start_spec("2027-11-07T00:30"), MARIN)
    assert start.iso(2 * 3600) == "2027-11-07T01:30:00-08:00"
    assert start.summary(3600)["finish_time"] == "2027-11-07T01:30:00-07:00"
    assert start.at(7200).astimezone(dt.UTC) - start.at(3600).astimezone(dt.UTC) == \
        dt.timedelta(hours=1)


@given(st.dates(dt.date(1990, 1, 1), dt.date(2090, 12, 31)), st.integers(0, 23),
       st.integers(0, 59), st.integers(-12 * 60, 14 * 60).map(lambda m: m - m % 15))
def test_offset_start_round_trips(day: dt.date, h: int, m: int, offset_min: int) -> None:
    sign = "-" if offset_min < 0 else "+"
    text = f"{day.isoformat()}T{h:02d}:{m:02d}{sign}{abs(offset_min) // 60:02d}:" \
           f"{abs(offset_min) % 60:02d}"
    start = resolve_start(parse_start_spec(text), None)
    assert start.iso() == f"{day.isoformat()}T{h:02d}:{m:02d}:00" + text[-6:].replace(
        "-00:00", "+00:00")
    assert start.at(3600.0) - start.time == dt.timedelta(hours=1)


def sunrise_to_sunset_h(lat_deg: float, declination_deg: float) -> float:
    """Day length from the textbook hour angle, cos H = (sin h0 - sin phi sin d) /
    (cos phi cos d), h0 = -0.833 deg (refraction and the sun's radius), H in hours * 15."""
    phi, d, h0 = (math.radians(x) for x in (lat_deg, declination_deg, -0.833))
    cos_h = (math.sin(h0) - math.sin(phi) * math.sin(d)) / (math.cos(phi) * math.cos(d))
    return 2.0 * math.degrees(math.acos(cos_h)) / 15.0


def test_day_length_follows_the_seasons_at_the_route() -> None:
    """Sunrise to sunset at the solstices and the equinox against the hour-angle formula
    (declination +-23.44 deg, ~0 at the March equinox); solar noon in May near 13:10 PDT
    (longitude 122.55 W: 12:10 local mean time, +1 h summer time, equation of time +4 min)."""
    def length_h(date: str) -> float:
        start = resolve_start(parse_start_spec(f"{date}T12:00"), MARIN)
        day = daylight_at(*MARIN, start)
        assert day.sunrise is not None and day.sunset is not None
        return (day.sunset - day.sunrise).total_seconds() / 3600.0

    for date, decl in (("2027-06-21", 23.44), ("2027-12-21", -23.44), ("2027-03-20", 0.0)):
        assert length_h(date) == pytest.approx(sunrise_to_sunset_h(MARIN[0], decl), abs=0.05)
    assert length_h("2027-06-21") - length_h("2027-12-21") > 5.0
    may = daylight_at(*MARIN, resolve_start(parse_start_spec("2027-05-10T07:30"), MARIN))
    assert may.sunrise is not None and may.sunset is not None
    noon = may.sunrise + (may.sunset - may.sunrise) / 2
    assert abs((noon - noon.replace(hour=13, minute=10)).total_seconds()) < 10 * 60
    assert may.summary()["sunrise"].endswith("-07:00")


def test_polar_night_and_day() -> None:
    svalbard = (78.2, 15.6)
    for date, polar in (("2027-12-21", "polar night"), ("2027-06-21", "polar day")):
        start = resolve_start(parse_start_spec(f"{date}T12:00+01:00"), None)
        day = daylight_at(*svalbard, start)
        assert day.polar == polar and day.sunrise is None
    night = resolve_start(parse_start_spec("2027-12-21T12:00Z"), None)
    (span,) = daylight_at(*svalbard, night).dark_spans(night, 3600.0)
    assert (span.begin_s, span.end_s) == (0.0, 3600.0)
