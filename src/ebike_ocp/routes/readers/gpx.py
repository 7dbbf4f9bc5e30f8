"""GPX reader: track points (all tracks and segments, in file order), else route points."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import gpxpy
import gpxpy.gpx
import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.routes.readers.raw import RawTrack, float_or_nan


def read_gpx(path: Path) -> RawTrack:
    """Read the points of a GPX file in file order.

    Track points of every track and segment are joined in file order (empty segments skipped);
    when the file has no track points, the points of its routes (``<rte>``) are used. Waypoints
    are never used.

    Raises:
        InputError: unreadable or malformed file, or fewer than two track or route points.
    """
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a UTF-8 text file ({exc.reason})") from exc
    except OSError as exc:
        raise InputError(f"{path}: cannot read file ({exc.strerror})") from exc
    try:
        gpx = gpxpy.parse(text)
    except (gpxpy.gpx.GPXException, ET.ParseError, ValueError, TypeError) as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"{path}: malformed GPX ({message})") from exc

    notes: list[str] = []
    segments = [seg.points for track in gpx.tracks for seg in track.segments if seg.points]
    lat, lon, ele, part = _points(segments)
    n_parts = len(segments)
    kind = "track segment"
    if not lat:
        routes = [route.points for route in gpx.routes if route.points]
        lat, lon, ele, part = _points(routes)
        n_parts = len(routes)
        kind = "route"
        if lat:
            notes.append(f"no track points: used the {len(lat)} points of {n_parts} route(s)")
    elif n_parts > 1:
        notes.append(
            f"joined {n_parts} non-empty track segments of {len(gpx.tracks)} track(s) in file order"
        )
    if len(lat) < 2:
        found = f"{len(lat)} point(s)"
        if gpx.waypoints:
            found += f" and {len(gpx.waypoints)} waypoint(s), which are not a path"
        raise InputError(f"{path}: fewer than two track or route points (found {found})")
    return RawTrack(
        elevation_m=np.asarray(ele, dtype=np.float64),
        lat_deg=np.asarray(lat, dtype=np.float64),
        lon_deg=np.asarray(lon, dtype=np.float64),
        part=np.asarray(part, dtype=np.int64),
        part_kind=kind,
        notes=notes,
    )


def _points(parts: list[list[Any]]) -> tuple[list[float], list[float], list[float], list[int]]:
    """The latitudes, longitudes and elevations of the points of ``parts`` (track segments or
    routes) in file order, and each point's part number."""
    lat: list[float] = []
    lon: list[float] = []
    ele: list[float] = []
    part: list[int] = []
    for k, points in enumerate(parts):
        for p in points:
            lat.append(float(p.latitude))
            lon.append(float(p.longitude))
            ele.append(float_or_nan(p.elevation))
            part.append(k)
    return lat, lon, ele, part
