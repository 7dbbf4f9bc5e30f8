"""FIT reader (fitdecode): record messages, or the cycling part of a multisport activity."""

from __future__ import annotations

import datetime as dt
import struct
import warnings
from dataclasses import dataclass
from pathlib import Path

import fitdecode
import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.routes.readers.raw import RawTrack

#: Degrees per FIT semicircle.
_SEMICIRCLE_DEG = 180.0 / 2**31
#: What fitdecode raises on a corrupt file: its own errors, and (on a file it cannot make sense
#: of) a ValueError or a failed internal assertion, an unpacking or lookup error, found by the
#: fuzz suite (tests/fuzz). Caught at the reader, so nothing else is hidden.
FIT_DECODER_ERRORS = (
    fitdecode.FitError, ValueError, AssertionError, struct.error, KeyError, IndexError,
    TypeError, OverflowError, EOFError,
)
#: FIT sports that count as riding a bicycle.
CYCLING_SPORTS = frozenset({"cycling", "e_biking"})


@dataclass
class _Session:
    sport: str
    start: dt.datetime | None
    end: dt.datetime | None


def _value(message: fitdecode.FitDataMessage, name: str) -> object:
    return message.get_value(name, fallback=None)


def _session(message: fitdecode.FitDataMessage) -> _Session:
    sport = _value(message, "sport")
    start = _value(message, "start_time")
    elapsed = _value(message, "total_elapsed_time")
    end = _value(message, "timestamp")
    if isinstance(start, dt.datetime) and isinstance(elapsed, int | float):
        end = start + dt.timedelta(seconds=float(elapsed))
    return _Session(
        sport=str(sport) if sport is not None else "unknown",
        start=start if isinstance(start, dt.datetime) else None,
        end=end if isinstance(end, dt.datetime) else None,
    )


def _float(value: object) -> float:
    return float(value) if isinstance(value, int | float) else float("nan")


def _decode(path: Path) -> tuple[list[dt.datetime | None], list[float], list[float],
                                 list[float], list[float], list[_Session], list[str]]:
    """The record messages' times, positions (degrees), elevations and distances, the session
    messages, and the decoder's warnings."""
    times: list[dt.datetime | None] = []
    lat: list[float] = []
    lon: list[float] = []
    ele: list[float] = []
    dist: list[float] = []
    sessions: list[_Session] = []
    fit_warnings: list[str] = []
    try:
        with warnings.catch_warnings(record=True) as caught, \
                fitdecode.FitReader(str(path)) as reader:
            warnings.simplefilter("always")
            for frame in reader:
                if not isinstance(frame, fitdecode.FitDataMessage):
                    continue
                if frame.name == "record":
                    ts = _value(frame, "timestamp")
                    times.append(ts if isinstance(ts, dt.datetime) else None)
                    lat.append(_float(_value(frame, "position_lat")) * _SEMICIRCLE_DEG)
                    lon.append(_float(_value(frame, "position_long")) * _SEMICIRCLE_DEG)
                    alt = _value(frame, "enhanced_altitude")
                    if alt is None:
                        alt = _value(frame, "altitude")
                    ele.append(_float(alt))
                    dist.append(_float(_value(frame, "distance")))
                elif frame.name == "session":
                    sessions.append(_session(frame))
        fit_warnings = [" ".join(str(w.message).split()) for w in caught]
    except FIT_DECODER_ERRORS as exc:
        what = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"{path}: truncated or corrupt FIT file ({what})") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read file ({exc.strerror})") from exc

    return times, lat, lon, ele, dist, sessions, fit_warnings


def _choose_sessions(times: list[dt.datetime | None], dist_a: np.ndarray,
                     sessions: list[_Session], cycling_only: bool, keep: np.ndarray,
                     part: np.ndarray, notes: list[str]) -> None:
    """Which records to keep (``keep``, and their session in ``part``, both set in place): with
    ``cycling_only`` in a multisport file the cycling sessions', else all; the choice noted."""
    n = len(times)
    sports = [s.sport for s in sessions]
    cycling = [s for s in sessions if s.sport in CYCLING_SPORTS and s.start and s.end]
    multisport = len(set(sports)) > 1
    if cycling_only and multisport and cycling:
        keep[:] = False
        for k, s in enumerate(cycling):
            inside = np.array([t is not None and s.start <= t <= s.end for t in times])
            keep |= inside
            part[inside] = k
        if keep.sum() >= 2:
            idx = np.flatnonzero(keep)
            d_rec = dist_a[idx]
            span = ""
            if np.isfinite(d_rec[0]) and np.isfinite(d_rec[-1]):
                span = f"km {d_rec[0] / 1000:.1f}-{d_rec[-1] / 1000:.1f} of the recorded distance, "
            notes.append(
                f"used the cycling part ({span}records {idx[0] + 1}-{idx[-1] + 1} of {n}) of the"
                f" multisport FIT file (sessions: {', '.join(sports)})"
            )
        else:
            keep[:] = True
            part[:] = 0
            notes.append(
                "used the whole FIT file: its cycling session contains no records"
                f" (sessions: {', '.join(sports)})"
            )
    elif sessions:
        notes.append(f"used the whole FIT file (sessions: {', '.join(sports)})")
    else:
        notes.append("used the whole FIT file (no session messages say which sport)")


def read_fit(path: Path, *, cycling_only: bool = True) -> RawTrack:
    """Read the record messages of a FIT activity in file order.

    Positions are semicircles (converted to degrees); elevation is ``enhanced_altitude`` or
    else ``altitude``. With ``cycling_only`` and a multisport file whose session messages give
    the sport and time span of each part, only the records inside the cycling session(s) are
    kept; otherwise the whole file. The choice is stated in the notes. Records without a position
    are skipped (noted) when at least two have one; a file with no positions uses the recorded
    ``distance``.

    Raises:
        InputError: a truncated or corrupt FIT file, or fewer than two usable records.
    """
    times, lat, lon, ele, dist, sessions, fit_warnings = _decode(path)
    n = len(lat)
    if n < 2:
        raise InputError(f"{path}: fewer than two record messages ({n})")
    lat_a, lon_a = np.asarray(lat), np.asarray(lon)
    ele_a, dist_a = np.asarray(ele), np.asarray(dist)
    keep = np.ones(n, dtype=bool)
    part = np.zeros(n, dtype=np.int64)
    notes: list[str] = [f"FIT decoder: {w}" for w in dict.fromkeys(fit_warnings)][:3]

    _choose_sessions(times, dist_a, sessions, cycling_only, keep, part, notes)

    has_pos = keep & np.isfinite(lat_a) & np.isfinite(lon_a)
    if has_pos.sum() >= 2:
        if has_pos.sum() < keep.sum():
            notes.append(f"skipped {int(keep.sum() - has_pos.sum())} records without a position")
        sel = has_pos
        return RawTrack(elevation_m=ele_a[sel], lat_deg=lat_a[sel], lon_deg=lon_a[sel],
                        distance_m=dist_a[sel], part=part[sel], part_kind="session",
                        notes=notes)
    sel = keep & np.isfinite(dist_a)
    if sel.sum() < 2:
        raise InputError(f"{path}: fewer than two records with a position or a distance")
    notes.append("no positions: used the recorded distance; heading set to north")
    return RawTrack(elevation_m=ele_a[sel], distance_m=dist_a[sel], part=part[sel],
                    part_kind="session", notes=notes)
