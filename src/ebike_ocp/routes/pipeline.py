"""From raw points in file order to a :class:`Route` on a uniform, smoothed grid.

Steps (each documented in ``docs/routes.md``):

1. distance: haversine between consecutive positions (or the file's distance column);
2. drop points that repeat the previous position (their elevations are averaged);
3. note jumps longer than :data:`GAP_M` (they are bridged by a straight line and counted);
4. interpolate missing elevations over distance, refusing files where fewer than two points or
   fewer than half the points (:data:`MIN_ELEVATION_FRACTION`) have one;
5. remove elevation spikes with a Hampel filter over :data:`HAMPEL_WINDOW_M`;
6. interpolate onto a uniform grid of ``step_m`` and apply a centred moving average;
7. heading from the bearings between consecutive positions, smoothed via unit vectors;
8. positions (where the file has them) interpolated onto the grid by distance, unsmoothed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ebike_ocp.errors import InputError
from ebike_ocp.routes import limits
from ebike_ocp.routes.geo import heading_from_components, step_bearings_rad, step_distances_m
from ebike_ocp.routes.readers.raw import RawTrack
from ebike_ocp.routes.route import Route
from ebike_ocp.routes.smoothing import (
    hampel_despike,
    moving_average,
    resample_linear,
    uniform_grid,
)

#: A step between consecutive points longer than this is reported as a gap in the notes, m.
GAP_M = 500.0
#: Consecutive points closer than this are the same position, m.
DUPLICATE_M = 1e-3
#: At least this fraction of the points (and at least two) must carry an elevation.
MIN_ELEVATION_FRACTION = 0.5
#: Distance window of the spike filter, m.
HAMPEL_WINDOW_M = 100.0
#: Spike threshold in robust standard deviations of the window.
HAMPEL_SIGMAS = 3.0
#: A deviation from the window median below this is never a spike, m.
HAMPEL_MIN_DEVIATION_M = 3.0
#: Minimum length of the heading's moving average, m.
MIN_HEADING_WINDOW_M = 50.0


def _km(x: float) -> str:
    return f"{x / 1000.0:.1f} km"


def _run_means(values: NDArray[np.float64], group: NDArray[np.int64], n: int) -> NDArray:
    """Mean of the finite values in each group (NaN where a group has none)."""
    ok = np.isfinite(values)
    sums = np.bincount(group[ok], weights=values[ok], minlength=n)
    counts = np.bincount(group[ok], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def _positions(raw: RawTrack, source: str) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The points' latitudes and longitudes (None without positions), checked in range."""
    if not (raw.has_positions and raw.lat_deg is not None and raw.lon_deg is not None):
        return None, None
    lat = np.asarray(raw.lat_deg, dtype=np.float64)
    lon = np.asarray(raw.lon_deg, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(lat) | ~np.isfinite(lon) | (np.abs(lat) > 90.0)
                         | (np.abs(lon) > 180.0))
    if bad.size:
        j = int(bad[0])
        raise InputError(
            f"{source}: point {j + 1} has an invalid position (lat {lat[j]}, lon {lon[j]})"
        )
    return lat, lon


def _point_steps(raw: RawTrack, source: str, lat: np.ndarray | None, lon: np.ndarray | None,
                 ele: np.ndarray, part: np.ndarray, notes: list[str]) -> tuple[Any, ...]:
    """GPS glitches dropped (noted in ``notes``), then the distance between consecutive
    points: (lat, lon, ele, part, steps, number of points)."""
    n = raw.n_points
    index = np.arange(n)  # the file's point numbers of the points kept (0-based)
    dist_col = None if raw.distance_m is None else np.asarray(raw.distance_m, dtype=np.float64)
    if lat is not None and lon is not None:
        keep, n_glitches = limits.drop_glitches(lat, lon)
        if n_glitches:
            dropped = ", ".join(str(int(j) + 1) for j in np.flatnonzero(~keep)[:5])
            notes.append(
                f"dropped {n_glitches} point(s) more than {limits.GLITCH_JUMP_M / 1000:.0f} km "
                f"from both neighbours as GPS glitches (point {dropped}"
                f"{', ...' if n_glitches > 5 else ''})"
            )
            lat, lon, ele, part, index = lat[keep], lon[keep], ele[keep], part[keep], index[keep]
            if dist_col is not None:
                dist_col = dist_col[keep]
            n = int(keep.sum())
    if raw.distance_is_authoritative and dist_col is not None:
        steps = np.diff(dist_col)
    elif lat is not None and lon is not None:
        steps = step_distances_m(lat, lon)
        limits.check_steps(source, steps, index)
    elif dist_col is not None:
        steps = np.diff(dist_col)
        if np.any(steps < 0.0):
            j = int(np.flatnonzero(steps < 0.0)[0]) + 1
            raise InputError(f"{source}: recorded distance decreases at point {j + 1}")
    else:
        raise InputError(f"{source}: points have neither positions nor distances")
    return lat, lon, ele, part, steps, n


def _gap_notes(raw: RawTrack, steps: np.ndarray, distance: np.ndarray, part: np.ndarray,
               notes: list[str]) -> None:
    """Gaps: bridged by a straight line and counted (the convention of the shared README)."""
    for j in np.flatnonzero(steps > GAP_M):
        where = f"at {_km(distance[j])}"
        if part[j + 1] != part[j]:
            notes.append(
                f"a {_km(steps[j])} straight-line jump between {raw.part_kind} {part[j] + 1}"
                f" and {part[j + 1] + 1} ({where}) is counted as distance, not recorded path"
            )
        else:
            notes.append(
                f"a {_km(steps[j])} step without points {where} bridged by a straight line"
            )


def _filled_elevations(source: str, distance: np.ndarray, ele: np.ndarray,
                       notes: list[str]) -> np.ndarray:
    """Missing elevations interpolated along the distance (too few of them: an error)."""
    n_kept = len(ele)
    has_ele = np.isfinite(ele)
    k = int(has_ele.sum())
    if k == 0:
        raise InputError(f"{source}: has no elevation data: none of the {n_kept} points has one")
    if k < 2 or k < MIN_ELEVATION_FRACTION * n_kept:
        raise InputError(
            f"{source}: has no elevation data: only {k} of {n_kept} points have an elevation"
            f" (need at least two and {MIN_ELEVATION_FRACTION:.0%})"
        )
    if k < n_kept:
        ele = np.interp(distance, distance[has_ele], ele[has_ele])
        notes.append(f"interpolated {n_kept - k} points with no elevation")
    return ele


def _heading_and_positions(lat: np.ndarray | None, lon: np.ndarray | None,
                           distance: np.ndarray, grid: np.ndarray, smoothing_window_m: float,
                           notes: list[str]) -> tuple[Any, ...]:
    """The heading on the grid (smoothed) and the positions (not smoothed, so the trace
    stays on the road the file recorded): (heading, lat, lon)."""
    if lat is None or lon is None:
        notes.append("no positions: heading set to 0 (north)")
        return np.zeros_like(grid), None, None
    h = float(grid[1] - grid[0])
    bearing = step_bearings_rad(lat, lon)
    mid = 0.5 * (distance[:-1] + distance[1:])
    window = max(smoothing_window_m, MIN_HEADING_WINDOW_M)
    east = moving_average(resample_linear(mid, np.sin(bearing), grid), h, window)
    north = moving_average(resample_linear(mid, np.cos(bearing), grid), h, window)
    heading = heading_from_components(east, north)
    return heading, resample_linear(distance, lat, grid), resample_linear(distance, lon, grid)


def build_route(
    raw: RawTrack,
    *,
    name: str,
    source: str,
    step_m: float = 10.0,
    smoothing_window_m: float = 100.0,
) -> Route:
    """Turn raw points into a :class:`Route` (see the module docstring for the steps).

    Args:
        raw: the points in file order.
        name: route name.
        source: file path (used in messages and kept in the route).
        step_m: grid spacing, m (the actual spacing is ``L / ceil(L / step_m)``).
        smoothing_window_m: length of the centred moving average of the elevation, m.

    Raises:
        InputError: too few points, positions out of range, or too little elevation data.
    """
    notes = list(raw.notes)
    n = raw.n_points
    if n < 2:
        raise InputError(f"{source}: fewer than two track or route points ({n})")
    ele = np.asarray(raw.elevation_m, dtype=np.float64)
    part = raw.part if raw.part is not None else np.zeros(n, dtype=np.int64)

    # 1. distance between consecutive points
    lat, lon = _positions(raw, source)
    limits.check_elevations(source, ele)
    lat, lon, ele, part, steps, n = _point_steps(raw, source, lat, lon, ele, part, notes)

    # 2. drop repeated positions (a new group starts at every real step)
    new = np.concatenate(([True], steps > DUPLICATE_M))
    group = np.cumsum(new) - 1
    n_kept = int(group[-1]) + 1
    if n_kept < n:
        notes.append(f"dropped {n - n_kept} point(s) repeating the previous position")
        ele = _run_means(ele, group, n_kept)
        first = np.flatnonzero(new)
        part = part[first]
        if lat is not None and lon is not None:
            lat, lon = lat[first], lon[first]
        steps = steps[new[1:]]
    if n_kept < 2:
        raise InputError(f"{source}: fewer than two distinct positions ({n} points)")
    distance = np.concatenate(([0.0], np.cumsum(steps)))
    length = float(distance[-1])
    limits.check_length(source, length)

    # 3. gaps: bridged by a straight line and counted
    _gap_notes(raw, steps, distance, part, notes)

    # 4. missing elevations
    ele = _filled_elevations(source, distance, ele, notes)

    # 5. spikes
    ele, n_spikes = hampel_despike(
        distance, ele, window_m=HAMPEL_WINDOW_M, n_sigmas=HAMPEL_SIGMAS,
        min_deviation=HAMPEL_MIN_DEVIATION_M,
    )
    if n_spikes:
        notes.append(
            f"replaced {n_spikes} elevation spike(s) by their {HAMPEL_WINDOW_M:.0f} m median"
        )

    # 6. uniform grid and smoothing
    if not length > 0.0:
        raise InputError(f"{source}: route has zero length")
    grid = uniform_grid(length, step_m)
    h = float(grid[1] - grid[0])
    elevation = moving_average(resample_linear(distance, ele, grid), h, smoothing_window_m)
    limits.check_grades(source, grid, elevation)

    # 7. heading; 8. positions
    heading, lat_grid, lon_grid = _heading_and_positions(lat, lon, distance, grid,
                                                         smoothing_window_m, notes)

    return Route(name=name, distance_m=grid, elevation_m=elevation, heading_rad=heading,
                 source=source, notes=tuple(notes), lat_deg=lat_grid, lon_deg=lon_grid)
