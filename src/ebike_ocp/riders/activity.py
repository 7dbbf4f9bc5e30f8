"""Power (and cadence) from FIT and TCX activity files, on a 1-second grid, with time in motion.

Recorders log at 1 s or at irregular "smart" intervals and pause while stopped. The mean-maximal
power curve needs a regular series, and a coach's figures (mean power, moving time) need to know
which seconds the rider was riding. The rule (docs/model.md, "Rider fit"):

* A second is **in motion** when the latest sample's speed is at least :data:`MOVING_SPEED_MPS`
  (files with speed or distance), or, in a file with neither (an indoor trainer), when the
  latest sample's power or cadence is above zero. Stopped seconds keep their power (a track
  stand is zero or nearly) and are left out of moving time and of the mean power.
* A **gap** between samples longer than :data:`MAX_HOLD_S` is a recording gap while moving
  when the distance covered over it gives a mean speed of at least :data:`MOVING_SPEED_MPS`
  (smart recording, a GPS or sensor dropout): the earlier sample's power (and cadence) is held
  across it, as GoldenCheetah's "fix gaps in recording" and intervals.icu do. Otherwise (no
  distance, or no progress) it is a genuine stop or a paused recorder: zero power, not moving,
  so no effort is made longer than it was (GoldenCheetah, WKO).
* Gaps up to :data:`MAX_HOLD_S` hold the earlier sample whatever the speed (a 1-4 s recorder).

The FIT user profile's FTP, weight and power zones (and the session's threshold power) are read
when present (:attr:`Activity.profile`): a coach's own figures to set beside a fit.
"""

from __future__ import annotations

import datetime as dt
import gzip
import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import fitdecode
import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.io.reading import read_input_bytes

MAX_HOLD_S = 5.0  # a sample's power stands for the next seconds up to this gap
# Below this speed a bicycle is stopped (3.6 km/h, walking pace; Strava and GoldenCheetah use
# thresholds of 1-3.6 km/h for moving time): an assumption, documented in docs/model.md.
MOVING_SPEED_MPS = 1.0
# A power-meter reading above this is a spike (world-class sprinters peak near 2.5 kW).
MAX_PLAUSIBLE_POWER_W = 3000.0

_TCX_NS = "{http://www.garmin.com/xmlschemas/TrainingCenterDatabase/v2}"


@dataclass(frozen=True)
class Activity:
    """One activity's power on a 1-s grid: ``power_w[i]`` is the power in second i."""

    path: Path
    power_w: np.ndarray
    cadence_rpm: np.ndarray | None  # None: the file records no cadence
    n_samples: int  # records with a power value
    notes: list[str] = field(default_factory=list)
    # moving[i]: second i is in motion (module docstring); None: every second is
    moving: np.ndarray | None = None
    # the FIT profile's figures when present: ftp_w, mass_kg, power_zones_w, and the source
    # of each ("profile_sources"); empty for TCX or a file without them
    profile: dict = field(default_factory=dict)
    moving_rule: str = "every second (no speed, distance, cadence or gaps known)"

    @property
    def duration_s(self) -> float:
        """Elapsed time on the grid, s (stops included)."""
        return float(self.power_w.size)

    @property
    def moving_mask(self) -> np.ndarray:
        """True for each second in motion."""
        if self.moving is None:
            return np.ones(self.power_w.size, dtype=bool)
        return self.moving

    @property
    def moving_s(self) -> float:
        """Time in motion, s."""
        return float(self.moving_mask.sum())

    @property
    def mean_moving_power_w(self) -> float:
        """Mean power over the seconds in motion, W (what a coach calls the ride's mean)."""
        m = self.moving_mask
        return float(self.power_w[m].mean()) if m.any() else 0.0


def _open_bytes(path: Path) -> bytes:
    data = read_input_bytes(path, "activity file")
    if path.suffix.lower() == ".gz":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError) as exc:
            raise InputError(f"{path}: not a valid gzip file ({exc})") from None
    return data


def _kind(path: Path) -> str:
    suffixes = [s.lower() for s in path.suffixes]
    if suffixes and suffixes[-1] == ".gz":
        suffixes = suffixes[:-1]
    kind = suffixes[-1] if suffixes else ""
    if kind not in (".fit", ".tcx"):
        raise InputError(f"{path}: not a FIT or TCX activity file (by its name)")
    return kind


def read_activity(path: str | Path) -> Activity:
    """Read power and cadence from a FIT or TCX file (optionally .gz).

    Raises InputError for a file that cannot be read, is corrupt, or records no power.
    """
    path = Path(path)
    kind = _kind(path)
    data = _open_bytes(path)
    rec = _read_fit(path, data) if kind == ".fit" else _read_tcx(path, data)
    act = _to_grid(path, rec.times, rec.power, rec.cadence, speed=rec.speed,
                   distance=rec.distance)
    if rec.profile:
        act.profile.update(rec.profile)
    return act


@dataclass
class _Records:
    """The raw samples of a file: one entry per record (NaN where a value is missing)."""

    times: list = field(default_factory=list)
    power: list[float] = field(default_factory=list)
    cadence: list[float] = field(default_factory=list)
    speed: list[float] = field(default_factory=list)  # m/s
    distance: list[float] = field(default_factory=list)  # m
    profile: dict = field(default_factory=dict)


def _num(value: object) -> float:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return np.nan


def _field(frame: fitdecode.FitDataMessage, *names: str) -> float:
    for name in names:
        v = _num(frame.get_value(name, fallback=None))
        if np.isfinite(v):
            return v
    return np.nan


# (message, field) -> profile key; the FIT SDK's names (Profile.xlsx): the user profile holds
# the weight, zones_target the FTP, the session the threshold power the head unit used
_PROFILE_FIELDS = (
    ("user_profile", "weight", "mass_kg"),
    ("zones_target", "functional_threshold_power", "ftp_w"),
    ("user_profile", "functional_threshold_power", "ftp_w"),
    ("session", "threshold_power", "ftp_w"),
)


def _profile_of(frame: fitdecode.FitDataMessage, profile: dict) -> None:
    """Collect FTP, weight and power zones from a FIT message into ``profile``."""
    sources = profile.setdefault("profile_sources", {})
    for msg, name, key in _PROFILE_FIELDS:
        if frame.name == msg and key not in profile:
            v = _field(frame, name)
            if np.isfinite(v) and v > 0:
                profile[key] = v
                sources[key] = f"FIT {msg}.{name}"
    if frame.name == "power_zone":
        high = _field(frame, "high_value")
        if np.isfinite(high) and high > 0:
            profile.setdefault("power_zones_w", []).append(high)
            sources["power_zones_w"] = "FIT power_zone.high_value"


def _read_fit(path: Path, data: bytes) -> _Records:
    rec = _Records()
    try:
        with fitdecode.FitReader(io.BytesIO(data)) as reader:
            for frame in reader:
                if not isinstance(frame, fitdecode.FitDataMessage):
                    continue
                if frame.name != "record":
                    _profile_of(frame, rec.profile)
                    continue
                ts = frame.get_value("timestamp", fallback=None)
                if not isinstance(ts, dt.datetime):
                    continue
                rec.times.append(ts)
                rec.power.append(_num(frame.get_value("power", fallback=None)))
                rec.cadence.append(_num(frame.get_value("cadence", fallback=None)))
                rec.speed.append(_field(frame, "enhanced_speed", "speed"))
                rec.distance.append(_field(frame, "distance"))
    except fitdecode.FitError as exc:
        raise InputError(f"{path}: truncated or corrupt FIT file ({exc})") from None
    if rec.profile.get("profile_sources") == {}:
        rec.profile.clear()
    return rec


def _read_tcx(path: Path, data: bytes) -> _Records:
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputError(f"{path}: malformed TCX (XML) file ({exc})") from None
    rec = _Records()
    for tp in root.iter(f"{_TCX_NS}Trackpoint"):
        t_el = tp.find(f"{_TCX_NS}Time")
        if t_el is None or not t_el.text:
            continue
        try:
            ts = dt.datetime.fromisoformat(t_el.text.strip().replace("Z", "+00:00"))
        except ValueError:
            raise InputError(f"{path}: bad Trackpoint time {t_el.text.strip()!r}") from None
        watts = speed = np.nan
        for el in tp.iter():  # Watts and Speed sit in the ActivityExtension namespace (TPX)
            if el.tag.endswith("}Watts") or el.tag == "Watts":
                watts = _parse_float(path, "Watts", el.text)
            elif el.tag.endswith("}Speed") or el.tag == "Speed":
                speed = _parse_float(path, "Speed", el.text)
        cad_el = tp.find(f"{_TCX_NS}Cadence")
        cad = _parse_float(path, "Cadence", cad_el.text) if cad_el is not None else np.nan
        dist_el = tp.find(f"{_TCX_NS}DistanceMeters")
        dist = _parse_float(path, "DistanceMeters", dist_el.text) if dist_el is not None \
            else np.nan
        rec.times.append(ts)
        rec.power.append(watts)
        rec.cadence.append(cad)
        rec.speed.append(speed)
        rec.distance.append(dist)
    return rec


def _parse_float(path: Path, what: str, text: str | None) -> float:
    try:
        return float((text or "").strip())
    except ValueError:
        raise InputError(f"{path}: bad {what} value {text!r}") from None


def _to_grid(path: Path, times: list, power: list[float], cadence: list[float], *,
             speed: list[float] | None = None, distance: list[float] | None = None) -> Activity:
    """The samples on a 1-s grid with the moving mask (module docstring for the rules)."""
    p = np.asarray(power, dtype=float)
    has = np.isfinite(p)
    if not has.any():
        raise InputError(f"{path}: the file records no power (a power meter is needed to fit "
                         "a rider)")
    if times[0].tzinfo is None:
        times = [t.replace(tzinfo=dt.UTC) for t in times]
    t0 = times[0]
    t = np.array([(ti - t0).total_seconds() for ti in times])
    order = np.argsort(t, kind="stable")
    t, p = t[order], p[order]
    nan = np.full(t.size, np.nan)
    c = np.asarray(cadence, dtype=float)[order]
    v = (np.asarray(speed, dtype=float) if speed else nan)[order]
    d = (np.asarray(distance, dtype=float) if distance else nan)[order]
    notes: list[str] = []
    spikes = p > MAX_PLAUSIBLE_POWER_W
    if spikes.any():
        notes.append(f"dropped {int(spikes.sum())} power readings above "
                     f"{MAX_PLAUSIBLE_POWER_W:.0f} W as spikes")
        p[spikes] = np.nan
    p[p < 0] = np.nan
    keep = np.isfinite(p)
    t_k, p_k, c_k = t[keep] - t[keep][0], p[keep], c[keep]
    v_k, d_k = _speed_of(t_k, v[keep], d[keep])
    n = int(np.floor(t_k[-1])) + 1
    sec = np.arange(n, dtype=float)
    # For each second, the latest sample at or before it.
    idx = np.searchsorted(t_k, sec, side="right") - 1
    age = sec - t_k[idx]
    gap_after = np.append(np.diff(t_k), np.inf)[idx]  # the gap the second lies in
    has_speed = bool(np.isfinite(v_k).any())
    # a gap while moving: the distance over the gap gives a riding speed
    nxt = np.minimum(idx + 1, t_k.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        gap_speed = (d_k[nxt] - d_k[idx]) / np.where(gap_after > 0, gap_after, np.inf)
    moving_gap = np.isfinite(gap_after) & (gap_speed >= MOVING_SPEED_MPS)
    live = (age < MAX_HOLD_S) | moving_gap
    grid = np.where(live, p_k[idx], 0.0)
    has_cad = bool(np.isfinite(c_k).any())
    cad = np.where(live, np.nan_to_num(c_k, nan=0.0)[idx], 0.0)
    if has_speed:
        moving = live & (np.nan_to_num(v_k[idx], nan=0.0) >= MOVING_SPEED_MPS)
        rule = (f"speed >= {MOVING_SPEED_MPS * 3.6:.1f} km/h; gaps over {MAX_HOLD_S:.0f} s "
                "held where the distance grew at that speed")
        stop_what = f"speed below {MOVING_SPEED_MPS * 3.6:.1f} km/h"
    else:
        moving = live & ((grid > 0.0) | (cad > 0.0))
        rule = (f"no speed in the file: power or cadence above zero; gaps over "
                f"{MAX_HOLD_S:.0f} s are stops")
        stop_what = "no power and no cadence"
    held = int((moving_gap & (age >= MAX_HOLD_S)).sum())
    if held:
        notes.append(f"{held} s of recording gaps while moving (gaps over {MAX_HOLD_S:.0f} s "
                     "with the distance growing) held at the earlier sample's power")
    gaps = int((~live).sum())
    if gaps:
        notes.append(f"{gaps} s without a power reading (pauses, stops: gaps > "
                     f"{MAX_HOLD_S:.0f} s) counted as zero power and not moving")
    stopped = int((live & ~moving).sum())
    if stopped:
        notes.append(f"{stopped} s recorded while stopped ({stop_what}) left out of "
                     "moving time")
    return Activity(path=path, power_w=grid, cadence_rpm=cad if has_cad else None,
                    n_samples=int(keep.sum()), notes=notes, moving=moving, moving_rule=rule)


def _speed_of(t_s: np.ndarray, v_mps: np.ndarray, d_m: np.ndarray) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """Speed and distance at each sample, m/s and m: the recorded speed, else the slope of the
    distance; the distance, else the integral of the speed (NaN where neither is known)."""
    d = d_m.copy()
    if not np.isfinite(d).any() and np.isfinite(v_mps).any():
        vv = np.nan_to_num(v_mps, nan=0.0)
        d = np.concatenate([[0.0], np.cumsum(vv[:-1] * np.diff(t_s))])
    elif np.isfinite(d).any() and not np.isfinite(d).all():
        ok = np.isfinite(d)
        d = np.interp(t_s, t_s[ok], d[ok])
    v = v_mps.copy()
    if not np.isfinite(v).any() and np.isfinite(d).any():
        dt_s = np.diff(t_s)
        slope = np.diff(d) / np.where(dt_s > 0, dt_s, np.inf)
        v = np.append(slope, slope[-1] if slope.size else 0.0)  # speed over the next interval
    return v, d
