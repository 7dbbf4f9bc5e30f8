"""TCX (Garmin Training Center) reader: the Trackpoints of every Track, in file order."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.routes.readers.raw import RawTrack


def _local(tag: str) -> str:
    """Tag name without its ``{namespace}``."""
    return tag.rsplit("}", 1)[-1]


def _child_text(elem: ET.Element, name: str) -> str | None:
    for child in elem:
        if _local(child.tag) == name:
            return (child.text or "").strip()
    return None


def _number(text: str | None, path: Path, what: str, index: int) -> float:
    if text is None or text == "":
        return float("nan")
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{path}: Trackpoint {index}: {what} is not a number: {text!r}") from None


def read_tcx(path: Path) -> RawTrack:
    """Read Trackpoints (``Position``, ``AltitudeMeters``, ``DistanceMeters``) in file order.

    Every ``Track`` is a part. Trackpoints without a position are skipped (noted) when at least
    two have one; a file with no positions at all uses ``DistanceMeters`` instead.

    Raises:
        InputError: malformed XML, fewer than two usable Trackpoints, a non-numeric value.
    """
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise InputError(f"{path}: malformed TCX ({exc})") from exc
    except OSError as exc:
        raise InputError(f"{path}: cannot read file ({exc.strerror})") from exc

    lat: list[float] = []
    lon: list[float] = []
    ele: list[float] = []
    dist: list[float] = []
    part: list[int] = []
    n_tracks = 0
    index = 0
    for track in tree.getroot().iter():
        if _local(track.tag) != "Track":
            continue
        had_points = False
        for tp in track:
            if _local(tp.tag) != "Trackpoint":
                continue
            index += 1
            position = next((c for c in tp if _local(c.tag) == "Position"), None)
            if position is not None:
                lat.append(_number(_child_text(position, "LatitudeDegrees"), path, "latitude",
                                   index))
                lon.append(_number(_child_text(position, "LongitudeDegrees"), path, "longitude",
                                   index))
            else:
                lat.append(float("nan"))
                lon.append(float("nan"))
            ele.append(_number(_child_text(tp, "AltitudeMeters"), path, "AltitudeMeters", index))
            dist.append(_number(_child_text(tp, "DistanceMeters"), path, "DistanceMeters", index))
            part.append(n_tracks)
            had_points = True
        if had_points:
            n_tracks += 1

    lat_a, lon_a = np.asarray(lat), np.asarray(lon)
    ele_a, dist_a = np.asarray(ele), np.asarray(dist)
    part_a = np.asarray(part, dtype=np.int64)
    notes: list[str] = []
    has_pos = np.isfinite(lat_a) & np.isfinite(lon_a)
    if has_pos.sum() >= 2:
        if not has_pos.all():
            notes.append(f"skipped {int((~has_pos).sum())} Trackpoints without a position")
        keep = has_pos
        raw = RawTrack(elevation_m=ele_a[keep], lat_deg=lat_a[keep], lon_deg=lon_a[keep],
                       part=part_a[keep], part_kind="track", notes=notes)
    else:
        keep = np.isfinite(dist_a)
        if keep.sum() < 2:
            raise InputError(
                f"{path}: fewer than two Trackpoints with a position or a distance"
                f" ({index} Trackpoints)"
            )
        notes.append("no positions: used DistanceMeters; heading set to north")
        raw = RawTrack(elevation_m=ele_a[keep], distance_m=dist_a[keep], part=part_a[keep],
                       part_kind="track", notes=notes)
    if n_tracks > 1:
        notes.append(f"joined {n_tracks} tracks in file order")
    return raw
