"""FIT course and FIT workout files, encoded with Garmin's FIT SDK (``garmin-fit-sdk``).

Garmin's own SDK is used rather than hand-written binary: it carries the FIT profile (message
and field numbers, base types, scales and offsets, CRCs) that devices are tested against, and
Garmin keeps it in step with the profile. Values follow the FIT cookbook recipes "Encoding FIT
Course Files" and "Encoding FIT Workout Files".

* Course: file_id, course, lap, timer start event, one record per plan row (position,
  altitude, distance, timestamp = start + plan time, so a device's virtual partner rides the
  plan), timer stop event, and one course point at each section start whose name carries the
  rider's target ('3 Climb 185W').
* Workout: one step per section, ended by distance (the section's length), with a power
  target band centred on the section's target (none where the target is to coast).
"""

from __future__ import annotations

import datetime as dt

from garmin_fit_sdk import Encoder, Profile

from ebike_ocp.export.cues import CueSheet, target_w
from ebike_ocp.export.positions import plan_track

#: FIT custom power targets above this value are watts (+1000); below, % of FTP.
FIT_POWER_OFFSET_W = 1000
#: Half-width of a workout step's power band: the larger of this and :data:`BAND_FRACTION`
#: of the target, W.
BAND_MIN_W = 10
BAND_FRACTION = 0.05
#: FIT course and workout names are kept short for head units.
NAME_CHARS = 15

_MESG = Profile["mesg_num"]


def _semicircles(deg: float) -> int:
    return round(deg * (2**31) / 180.0)


def power_band_w(target: int) -> tuple[int, int]:
    """(low, high) W of a workout step: symmetric about ``target`` so its centre is the cue."""
    half = max(BAND_MIN_W, round(BAND_FRACTION * target))
    return target - half, target + half


def start_datetime(sheet: CueSheet, today: dt.date | None = None) -> dt.datetime:
    """The course's start time: the sheet's dated start, else today (UTC) at midnight."""
    if sheet.start is not None:
        return sheet.start.time
    day = today or dt.datetime.now(dt.UTC).date()
    start = dt.datetime(day.year, day.month, day.day, tzinfo=dt.UTC)
    return start


def stamp_at(t0: dt.datetime, elapsed_s: float) -> dt.datetime:
    """``elapsed_s`` s after ``t0``, counted on the instant (UTC) and read in ``t0``'s zone: a
    zoned datetime plus a timedelta is wall-clock arithmetic, an hour off across a change of
    the clocks."""
    return (t0.astimezone(dt.UTC) + dt.timedelta(seconds=float(elapsed_s))).astimezone(
        t0.tzinfo)


def _file_id(encoder: Encoder, kind: str, created: dt.datetime) -> None:
    encoder.on_mesg(_MESG["FILE_ID"], {
        "type": kind, "manufacturer": "development", "product": 0,
        "time_created": created, "serial_number": 1,
    })


def course_fit(sheet: CueSheet, *, name: str | None = None,
               today: dt.date | None = None) -> bytes:
    """A FIT course of the plan (see the module docstring); needs a plan with positions."""
    track = plan_track(sheet.plan, "a FIT course", sheet.track)
    t0 = start_datetime(sheet, today)
    stamps = [stamp_at(t0, t) for t in track.time_s]
    enc = Encoder()
    _file_id(enc, "course", t0)
    enc.on_mesg(_MESG["COURSE"], {"name": (name or sheet.title)[:NAME_CHARS],
                                  "sport": "cycling"})
    total_s = float(track.time_s[-1])
    enc.on_mesg(_MESG["LAP"], {
        "message_index": 0, "timestamp": stamps[-1], "start_time": stamps[0],
        "total_elapsed_time": total_s, "total_timer_time": total_s,
        "total_distance": float(track.distance_m[-1]),
        "start_position_lat": _semicircles(track.lat_deg[0]),
        "start_position_long": _semicircles(track.lon_deg[0]),
        "end_position_lat": _semicircles(track.lat_deg[-1]),
        "end_position_long": _semicircles(track.lon_deg[-1]),
    })
    enc.on_mesg(_MESG["EVENT"], {"timestamp": stamps[0], "event": "timer",
                                 "event_type": "start", "event_group": 0})
    for i, stamp in enumerate(stamps):
        enc.on_mesg(_MESG["RECORD"], {
            "timestamp": stamp,
            "position_lat": _semicircles(track.lat_deg[i]),
            "position_long": _semicircles(track.lon_deg[i]),
            "altitude": float(track.elevation_m[i]),
            "distance": float(track.distance_m[i]),
            "speed": float(track.v_mps[i]),
        })
    enc.on_mesg(_MESG["EVENT"], {"timestamp": stamps[-1], "event": "timer",
                                 "event_type": "stop_disable_all", "event_group": 0})
    for j, s in enumerate(sheet.sections):
        lat, lon = track.position_at(s.start_m)
        enc.on_mesg(_MESG["COURSE_POINT"], {
            "message_index": j, "timestamp": stamp_at(t0, s.start_time_s),
            "position_lat": _semicircles(lat),
            "position_long": _semicircles(lon),
            "distance": s.start_m,
            "type": "generic",
            "name": sheet.label(s),
        })
    return bytes(enc.close())


def workout_fit(sheet: CueSheet, *, name: str | None = None,
                today: dt.date | None = None) -> bytes:
    """A FIT workout: one distance-ended step per section with its power band."""
    t0 = start_datetime(sheet, today)
    enc = Encoder()
    _file_id(enc, "workout", t0)
    enc.on_mesg(_MESG["WORKOUT"], {"wkt_name": (name or sheet.title)[:NAME_CHARS],
                                   "sport": "cycling",
                                   "num_valid_steps": len(sheet.sections)})
    for j, s in enumerate(sheet.sections):
        target = target_w(s.p_rider_w)
        step = {
            "message_index": j,
            "wkt_step_name": sheet.label(s),
            "duration_type": "distance",
            # duration_value holds the duration_distance sub-field: centimetres
            "duration_value": round(100.0 * s.length_m),
            "intensity": "active",
            "notes": sheet.describe(s),
        }
        if target > 0:
            low, high = power_band_w(target)
            step.update({"target_type": "power", "target_value": 0,
                         "custom_target_value_low": max(0, low) + FIT_POWER_OFFSET_W,
                         "custom_target_value_high": high + FIT_POWER_OFFSET_W})
        else:
            step.update({"target_type": "open", "target_value": 0})
        enc.on_mesg(_MESG["WORKOUT_STEP"], step)
    return bytes(enc.close())
