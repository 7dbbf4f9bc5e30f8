"""CSV reader (and writer) for plain route tables with a header row.

Accepted columns (names are case-insensitive, surrounding spaces ignored):

* distance: ``distance_m`` or ``distance_km``;
* elevation: ``elevation_m``, ``elevation``, ``ele`` or ``altitude_m``;
* position: ``lat`` / ``latitude`` and ``lon`` / ``lng`` / ``longitude`` (degrees).

A table needs an elevation column and a distance column, positions, or both (then the distance
column is the distance and the positions give the heading). Other columns are ignored. Lines
starting with ``#`` before the header are comments. The delimiter is a comma (a semicolon or a tab
is detected from the header). Every cell of a used column must be a finite number and the
distance must strictly increase; otherwise the file is refused naming the line.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ebike_ocp.errors import InputError
from ebike_ocp.routes.readers.raw import RawTrack
from ebike_ocp.routes.smoothing import first_not_increasing

_DISTANCE = {"distance_m": 1.0, "distance_km": 1000.0}
_ELEVATION = ("elevation_m", "elevation", "ele", "altitude_m")
_LAT = ("lat", "latitude")
_LON = ("lon", "lng", "longitude")


def _find(header: Sequence[str], names: Sequence[str], path: Path) -> int | None:
    hits = [i for i, h in enumerate(header) if h in names]
    if len(hits) > 1:
        raise InputError(f"{path}: more than one column among {', '.join(names)}")
    return hits[0] if hits else None


def read_csv(path: Path) -> RawTrack:
    """Read a route table; see the module docstring for the accepted columns.

    Raises:
        InputError: no header, missing columns, an empty / non-numeric / NaN cell, a short row,
            a latitude or longitude out of range, or a distance that does not strictly increase.
    """
    first, rows = _table_rows(path)
    header = [h.strip().lower() for h in rows[0]]
    i_dist, i_ele, i_lat, i_lon = _columns(header, path)

    used = [(i_dist, header[i_dist] if i_dist is not None else ""), (i_ele, header[i_ele])]
    if i_lat is not None and i_lon is not None:
        used += [(i_lat, header[i_lat]), (i_lon, header[i_lon])]
    columns = _cells(rows, first, used, path)
    n = len(columns[i_ele])
    if n < 2:
        raise InputError(f"{path}: fewer than two data rows ({n})")

    data_lines = [first + 1 + k for k, row in enumerate(rows[1:], start=1)
                  if any(cell.strip() for cell in row)]
    distance = None
    if i_dist is not None:
        distance = _distance(columns[i_dist], header[i_dist], data_lines, path)
    lat = lon = None
    if i_lat is not None and i_lon is not None:
        lat = np.asarray(columns[i_lat], dtype=np.float64)
        lon = np.asarray(columns[i_lon], dtype=np.float64)
        for name, arr, limit in ((header[i_lat], lat, 90.0), (header[i_lon], lon, 180.0)):
            out = np.flatnonzero(np.abs(arr) > limit)
            if out.size:
                j = int(out[0])
                raise InputError(
                    f"{path}: line {data_lines[j]}: {name} {arr[j]:g} is outside ±{limit:g}°"
                )
    return RawTrack(
        elevation_m=np.asarray(columns[i_ele], dtype=np.float64),
        lat_deg=lat,
        lon_deg=lon,
        distance_m=distance,
        part=np.zeros(n, dtype=np.int64),
        part_kind="table",
        distance_is_authoritative=distance is not None,
    )


def _table_rows(path: Path) -> tuple[int, list[list[str]]]:
    """The file's rows from its header on, split at the delimiter the header uses, and the
    header's index among the file's lines (comments and blank lines before it skipped)."""
    try:
        with path.open(encoding="utf-8-sig", newline="") as fh:
            lines = fh.read().splitlines()
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a UTF-8 text file ({exc.reason})") from exc
    except OSError as exc:
        raise InputError(f"{path}: cannot read file ({exc.strerror})") from exc

    first = 0
    while first < len(lines) and (not lines[first].strip() or lines[first].lstrip()[0] == "#"):
        first += 1
    if first == len(lines):
        raise InputError(f"{path}: empty CSV file (no header row)")
    header_line = lines[first]
    delimiter = ","
    if "," not in header_line:
        if ";" in header_line:
            delimiter = ";"
        elif "\t" in header_line:
            delimiter = "\t"
    return first, list(csv.reader(lines[first:], delimiter=delimiter))


def _columns(header: list[str], path: Path) -> tuple[int | None, int, int | None, int | None]:
    """The indices of the distance, elevation, latitude and longitude columns (None where
    there is none); an error where the table lacks what a route needs."""
    i_dist = _find(header, tuple(_DISTANCE), path)
    i_ele = _find(header, _ELEVATION, path)
    i_lat = _find(header, _LAT, path)
    i_lon = _find(header, _LON, path)
    if i_ele is None:
        raise InputError(
            f"{path}: has no elevation data: no column named {', '.join(_ELEVATION)}"
            f" (header: {', '.join(header)})"
        )
    if (i_lat is None) != (i_lon is None):
        raise InputError(f"{path}: has a latitude or a longitude column but not both")
    if i_dist is None and i_lat is None:
        raise InputError(
            f"{path}: needs a distance_m or distance_km column, or lat and lon columns"
            f" (header: {', '.join(header)})"
        )
    return i_dist, i_ele, i_lat, i_lon


def _cells(rows: list[list[str]], first: int, used: list[tuple[int | None, str]],
           path: Path) -> dict[int, list[float]]:
    """The numbers of the ``used`` columns (index, name) in the data rows (blank rows skipped),
    each cell checked to be a finite number."""
    columns: dict[int, list[float]] = {i: [] for i, _ in used if i is not None}
    for k, row in enumerate(rows[1:], start=1):
        line_no = first + 1 + k
        if not any(cell.strip() for cell in row):
            continue
        for i, name in used:
            if i is None:
                continue
            if i >= len(row):
                raise InputError(f"{path}: line {line_no}: missing {name} cell")
            cell = row[i].strip()
            try:
                value = float(cell)
            except ValueError:
                shown = cell if cell else "(empty)"
                raise InputError(
                    f"{path}: line {line_no}: {name} is not a number: {shown!r}"
                ) from None
            if not math.isfinite(value):
                raise InputError(f"{path}: line {line_no}: {name} is {cell!r}, not a number")
            columns[i].append(value)
    return columns


def _distance(values: list[float], name: str, data_lines: list[int], path: Path) -> np.ndarray:
    """The distance column in metres, checked finite and strictly increasing."""
    with np.errstate(over="ignore"):
        distance = np.asarray(values, dtype=np.float64) * _DISTANCE[name]
    huge = np.flatnonzero(~np.isfinite(distance))
    if huge.size:
        j = int(huge[0])
        raise InputError(
            f"{path}: line {data_lines[j]}: {name} {values[j]:g} is too large"
        )
    j = first_not_increasing(distance)
    if j is not None:
        raise InputError(
            f"{path}: line {data_lines[j]}: {name} {values[j]:g} does not"
            f" increase (previous row {values[j - 1]:g})"
        )
    return distance


def write_csv(
    path: Path,
    distance_m: ArrayLike,
    elevation_m: ArrayLike,
    lat_deg: ArrayLike | None = None,
    lon_deg: ArrayLike | None = None,
    *,
    comments: Sequence[str] = (),
) -> None:
    """Write a route table ``distance_m[,lat,lon],elevation_m`` that :func:`read_csv` reads back.

    ``comments`` become ``#`` lines above the header. Distances in m (3 decimals), positions in
    degrees (7 decimals), elevations in m (2 decimals).
    """
    d = np.asarray(distance_m, dtype=np.float64)
    e = np.asarray(elevation_m, dtype=np.float64)
    with_pos = lat_deg is not None and lon_deg is not None
    la = np.asarray(lat_deg, dtype=np.float64) if with_pos else None
    lo = np.asarray(lon_deg, dtype=np.float64) if with_pos else None
    with path.open("w", encoding="utf-8", newline="") as fh:
        for comment in comments:
            fh.write(f"# {comment}\n")
        fh.write("distance_m,lat,lon,elevation_m\n" if with_pos else "distance_m,elevation_m\n")
        for k in range(d.size):
            if la is not None and lo is not None:
                fh.write(f"{d[k]:.3f},{la[k]:.7f},{lo[k]:.7f},{e[k]:.2f}\n")
            else:
                fh.write(f"{d[k]:.3f},{e[k]:.2f}\n")
