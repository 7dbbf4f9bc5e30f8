"""Warnings for a ride planned to start before sunrise or to end after sunset, naming the
section (and the kilometre) where the dark begins or ends: one statement per stretch of the
ride in the dark (:meth:`ebike_ocp.day.Daylight.dark_spans`), its clock times those of the
route's time zone."""

from __future__ import annotations

import datetime as dt
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ebike_ocp.day import Daylight, RideStart
    from ebike_ocp.export.cues import CueSheet


def _where(sheet: CueSheet, elapsed_s: float) -> str:
    """'section 7 (km 112.0-121.5), at km 118.3' for the plan's position at ``elapsed_s``."""
    t, d = sheet.plan.column("time_s"), sheet.plan.column("distance_m")
    km = float(np.interp(elapsed_s, t, d)) / 1000.0
    sec = next((s for s in sheet.sections if s.end_time_s >= elapsed_s), sheet.sections[-1])
    return (f"section {sec.index} (km {sec.start_m / 1000:.1f}-{sec.end_m / 1000:.1f}), "
            f"at km {km:.1f}")


def span_text(seconds: float) -> str:
    """'under a minute', '29 min', '2 h 50 min', '3 h' (to the nearest minute)."""
    m = round(abs(seconds) / 60.0)
    if m == 0:
        return "under a minute"
    if m < 60:
        return f"{m} min"
    return f"{m // 60} h" + (f" {m % 60} min" if m % 60 else "")


def _clock(day: Daylight, start: RideStart, when: dt.datetime) -> str:
    """'20:09' in the route's zone, with the zone's name when the sheet's clock is another."""
    text = f"{when.astimezone(day.tz):%H:%M}"
    return text if day.zone == start.zone else f"{text} {day.zone}"


def _at(day: Daylight, start: RideStart, when: dt.datetime | None) -> str:
    """' (20:09)' for a sunset or sunrise the stretch has (:func:`_clock`), '' for none."""
    return "" if when is None else f" ({_clock(day, start, when)})"


def darkness_notes(sheet: CueSheet) -> list[str]:
    """One line per stretch of the ride in the dark (none for a ride in daylight, or without
    a start and position)."""
    day, start = sheet.daylight, sheet.start
    if day is None or start is None or not sheet.sections:
        return []
    total = sheet.travel_time_s
    t0 = start.time.astimezone(dt.UTC)
    t1 = t0 + dt.timedelta(seconds=total)
    notes = []
    for span in day.dark_spans(start, total):
        dusk, dawn = span.sunset, span.sunrise
        if span.begin_s <= 0.0 and span.end_s >= total:  # all of it
            if dusk is None and dawn is None:
                notes.append(f"dark: the sun does not rise at the route on "
                             f"{day.local_date(start).isoformat()}; the whole ride is in the dark")
                continue
            parts = []
            if dusk is not None:
                parts.append(f"starts {span_text((t0 - dusk).total_seconds())} after "
                             f"sunset{_at(day, start, dusk)}")
            if dawn is not None:
                parts.append(f"ends {span_text((dawn - t1).total_seconds())} before "
                             f"sunrise{_at(day, start, dawn)}")
            notes.append("dark: the whole ride is in the dark: it " + " and ".join(parts))
        elif span.begin_s <= 0.0:  # starts in the dark, daylight comes
            notes.append(f"dark: starts {span_text(span.end_s)} before "
                         f"sunrise{_at(day, start, dawn)}; "
                         f"daylight from {_where(sheet, span.end_s)}")
        elif span.end_s >= total:  # ends in the dark
            notes.append(f"dark: ends {span_text(total - span.begin_s)} after "
                         f"sunset{_at(day, start, dusk)}; "
                         f"darkness begins in {_where(sheet, span.begin_s)}")
        else:  # a night within the ride
            notes.append(f"dark: {span_text(span.end_s - span.begin_s)} in the dark, from "
                         f"sunset{_at(day, start, dusk)} to sunrise{_at(day, start, dawn)}: "
                         "darkness begins in "
                         f"{_where(sheet, span.begin_s)}, daylight from "
                         f"{_where(sheet, span.end_s)}")
    return notes
