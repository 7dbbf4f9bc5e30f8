"""A recorded ride as time series: time, position, elevation, distance, speed, power.

GPX (track points with ``<time>``; power and cadence from the usual ``<extensions>``: Garmin's
TrackPointExtension, Strava's ``<power>``) and FIT (``record`` messages; ``lap`` start times).
Points are put in time order; repeated timestamps keep the first point. Every series is in SI
units; a series the file does not record is None.
"""

from __future__ import annotations

import datetime as dt
import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ebike_ocp.errors import InputError
from ebike_ocp.io.reading import read_input_bytes
from ebike_ocp.routes.geo import step_distances_m

#: FIT positions are in semicircles: 2^31 of them make 180 degrees.
_SEMICIRCLE_DEG = 180.0 / 2.0**31
#: A power reading above this is a spike (sprinters peak near 2.5 kW).
MAX_POWER_W = 3000.0
#: Speed from positions: distance over this window, s (GPS positions jitter by metres).
SPEED_WINDOW_S = 4.0


@dataclass(frozen=True, eq=False)
class Recording:
    """One recorded ride, points in time order (arrays of equal length).

    Attributes:
        path: the file.
        time_s: seconds since the first point.
        lat_deg, lon_deg: positions, degrees (None: the file has none).
        elevation_m: recorded elevation, m (None: none recorded; NaN where a point lacks one).
        distance_m: distance ridden from the first point, m: the device's odometer when the
            file has one, else summed from the positions.
        speed_mps: the device's speed, m/s, else None (see :meth:`speed`).
        power_w: crank power, W (None: no power meter; NaN where a point lacks a reading).
        lap_start_s: the laps' start times, s since the first point (empty: no laps).
        start_utc: the first point's time.
        notes: what the reader did to the data, one sentence each.
        battery_soc: an e-bike's battery state of charge, 0-1 (FIT ``ebike_battery_level``),
            None when the file records none.
    """

    path: Path
    time_s: NDArray[np.float64]
    lat_deg: NDArray[np.float64] | None
    lon_deg: NDArray[np.float64] | None
    elevation_m: NDArray[np.float64] | None
    distance_m: NDArray[np.float64]
    speed_mps: NDArray[np.float64] | None
    power_w: NDArray[np.float64] | None
    lap_start_s: NDArray[np.float64]
    start_utc: dt.datetime
    notes: list[str] = field(default_factory=list)
    battery_soc: NDArray[np.float64] | None = None

    @property
    def n_points(self) -> int:
        """Number of points."""
        return int(self.time_s.size)

    @property
    def has_power(self) -> bool:
        """Whether the file records power at any point."""
        return self.power_w is not None and bool(np.isfinite(self.power_w).any())

    @property
    def has_elevation(self) -> bool:
        """Whether the file records elevation at two or more points."""
        return self.elevation_m is not None and int(np.isfinite(self.elevation_m).sum()) >= 2

    @property
    def elapsed_s(self) -> float:
        """Time from the first to the last point, s."""
        return float(self.time_s[-1] - self.time_s[0])

    def speed(self) -> NDArray[np.float64]:
        """Speed at each point, m/s: the device's, else distance over time across
        :data:`SPEED_WINDOW_S` seconds centred on the point (positions are noisy)."""
        if self.speed_mps is not None and np.isfinite(self.speed_mps).all():
            return self.speed_mps
        t, d = self.time_s, self.distance_m
        half = 0.5 * SPEED_WINDOW_S
        lo = np.interp(np.maximum(t - half, t[0]), t, d)
        hi = np.interp(np.minimum(t + half, t[-1]), t, d)
        span = np.minimum(t + half, t[-1]) - np.maximum(t - half, t[0])
        return np.where(span > 0.0, (hi - lo) / np.where(span > 0.0, span, 1.0), 0.0)


def read_recording(path: str | Path) -> Recording:
    """Read a GPX or FIT ride (time series with positions or an odometer).

    Raises:
        InputError: an unreadable, malformed or unknown file, or fewer than two timed points.
    """
    path = Path(path)
    kind = path.suffix.lower()
    if kind not in (".gpx", ".fit"):
        raise InputError(f"{path}: not a GPX or FIT ride file (by its name)")
    data = read_input_bytes(path, "ride file")
    cols, laps = _read_fit(path, data) if kind == ".fit" else _read_gpx(path, data)
    return _assemble(path, cols, laps)


def _num(value: object, scale: float = 1.0) -> float:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value) * scale
    return np.nan


def _read_fit(path: Path, data: bytes) -> tuple[dict[str, list], list[dt.datetime]]:
    import fitdecode

    cols: dict[str, list] = {k: [] for k in ("t", "lat", "lon", "ele", "dist", "v", "p",
                                                 "soc")}
    laps: list[dt.datetime] = []
    try:
        with fitdecode.FitReader(io.BytesIO(data)) as reader:
            for frame in reader:
                if not isinstance(frame, fitdecode.FitDataMessage):
                    continue
                if frame.name == "lap":
                    start = frame.get_value("start_time", fallback=None)
                    if isinstance(start, dt.datetime):
                        laps.append(start)
                    continue
                if frame.name != "record":
                    continue
                ts = frame.get_value("timestamp", fallback=None)
                if not isinstance(ts, dt.datetime):
                    continue

                def get(*names: str, frame=frame) -> object:
                    for n in names:
                        value = frame.get_value(n, fallback=None)
                        if value is not None:
                            return value
                    return None

                cols["t"].append(ts)
                cols["lat"].append(_num(get("position_lat"), _SEMICIRCLE_DEG))
                cols["lon"].append(_num(get("position_long"), _SEMICIRCLE_DEG))
                cols["ele"].append(_num(get("enhanced_altitude", "altitude")))
                cols["dist"].append(_num(get("distance")))
                cols["v"].append(_num(get("enhanced_speed", "speed")))
                cols["p"].append(_num(get("power")))
                cols["soc"].append(_num(get("ebike_battery_level"), 0.01))
    except fitdecode.FitError as exc:
        raise InputError(f"{path}: truncated or corrupt FIT file ({exc})") from None
    return cols, laps


def _extension_value(point: object, names: tuple[str, ...]) -> float:
    for ext in getattr(point, "extensions", None) or []:
        for el in ext.iter():
            tag = el.tag.rsplit("}", 1)[-1].lower()
            if tag in names and el.text and el.text.strip():
                try:
                    return float(el.text.strip())
                except ValueError:
                    return np.nan
    return np.nan


def _read_gpx(path: Path, data: bytes) -> tuple[dict[str, list], list[dt.datetime]]:
    import gpxpy
    import gpxpy.gpx

    try:
        gpx = gpxpy.parse(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, gpxpy.gpx.GPXException, ET.ParseError, ValueError,
            TypeError) as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"{path}: malformed GPX ({message})") from None
    cols: dict[str, list] = {k: [] for k in ("t", "lat", "lon", "ele", "dist", "v", "p")}
    for track in gpx.tracks:
        for segment in track.segments:
            for pt in segment.points:
                if pt.time is None:
                    continue
                cols["t"].append(pt.time)
                cols["lat"].append(float(pt.latitude))
                cols["lon"].append(float(pt.longitude))
                cols["ele"].append(np.nan if pt.elevation is None else float(pt.elevation))
                cols["dist"].append(np.nan)
                cols["v"].append(np.nan)
                cols["p"].append(_extension_value(pt, ("power", "watts", "powerinwatts")))
    return cols, []


def _series(values: list[float], keep: NDArray[np.int64]) -> NDArray[np.float64] | None:
    arr = np.asarray(values, dtype=float)[keep]
    return arr if np.isfinite(arr).any() else None


def _assemble(path: Path, cols: dict[str, list], laps: list[dt.datetime]) -> Recording:
    times = [t if t.tzinfo is not None else t.replace(tzinfo=dt.UTC) for t in cols["t"]]
    if len(times) < 2:
        raise InputError(f"{path}: fewer than two timed points (a ride needs time stamps)")
    t0 = min(times)
    t = np.array([(ti - t0).total_seconds() for ti in times])
    order = np.argsort(t, kind="stable")
    first = np.concatenate(([True], np.diff(t[order]) > 0.0))
    keep = order[first]
    notes: list[str] = []
    if int((~first).sum()):
        notes.append(f"dropped {int((~first).sum())} points with a repeated time stamp")
    lat, lon = _series(cols["lat"], keep), _series(cols["lon"], keep)
    if lat is not None and lon is not None and not (np.isfinite(lat).all()
                                                    and np.isfinite(lon).all()):
        good = np.isfinite(lat) & np.isfinite(lon)
        idx = np.arange(lat.size)
        lat = np.interp(idx, idx[good], lat[good])
        lon = np.interp(idx, idx[good], lon[good])
        notes.append(f"{int((~good).sum())} points without a position interpolated")
    dist = _series(cols["dist"], keep)
    if dist is None or not np.isfinite(dist).all():
        if lat is None or lon is None:
            raise InputError(f"{path}: neither positions nor a distance record")
        dist = np.concatenate(([0.0], np.cumsum(step_distances_m(lat, lon))))
    dist = np.maximum.accumulate(dist - dist[0])
    power = _series(cols["p"], keep)
    if power is not None:
        bad = (power < 0.0) | (power > MAX_POWER_W)
        if bad.any():
            notes.append(f"dropped {int(bad.sum())} power readings outside [0, "
                         f"{MAX_POWER_W:.0f}] W")
            power = np.where(bad, np.nan, power)
    lap_s = np.array(sorted({(lt.replace(tzinfo=lt.tzinfo or dt.UTC) - t0).total_seconds()
                             for lt in laps}), dtype=float)
    speed = _series(cols["v"], keep)
    soc = _series(cols["soc"], keep) if "soc" in cols else None
    return Recording(path=path, time_s=t[keep], lat_deg=lat, lon_deg=lon,
                     elevation_m=_series(cols["ele"], keep), distance_m=dist,
                     speed_mps=speed, power_w=power, lap_start_s=lap_s, start_utc=t0,
                     notes=notes, battery_soc=soc)
