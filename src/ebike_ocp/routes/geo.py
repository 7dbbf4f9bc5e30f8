"""Great-circle geometry on a spherical Earth: distances and headings between positions.

All angles passed in are degrees of latitude / longitude (WGS84); distances are metres and
headings radians clockwise from north in ``[0, 2π)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Mean radius of the WGS84 ellipsoid, (2a + b) / 3, m.
EARTH_RADIUS_M = 6371008.8


def haversine_m(
    lat1_deg: ArrayLike, lon1_deg: ArrayLike, lat2_deg: ArrayLike, lon2_deg: ArrayLike
) -> NDArray[np.float64]:
    """Great-circle distance between two positions (degrees), m, by the haversine formula."""
    lat1 = np.radians(np.asarray(lat1_deg, dtype=np.float64))
    lat2 = np.radians(np.asarray(lat2_deg, dtype=np.float64))
    dlat = lat2 - lat1
    dlon = np.radians(np.asarray(lon2_deg, dtype=np.float64) - np.asarray(lon1_deg, dtype=float))
    a = np.sin(dlat / 2.0) ** 2 + np.cos(lat1) * np.cos(lat2) * np.sin(dlon / 2.0) ** 2
    return 2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


def initial_bearing_rad(
    lat1_deg: ArrayLike, lon1_deg: ArrayLike, lat2_deg: ArrayLike, lon2_deg: ArrayLike
) -> NDArray[np.float64]:
    """Initial great-circle bearing from position 1 to position 2, rad clockwise from north.

    The result lies in ``[0, 2π)``; it is 0 for coincident positions.
    """
    lat1 = np.radians(np.asarray(lat1_deg, dtype=np.float64))
    lat2 = np.radians(np.asarray(lat2_deg, dtype=np.float64))
    dlon = np.radians(np.asarray(lon2_deg, dtype=np.float64) - np.asarray(lon1_deg, dtype=float))
    y = np.sin(dlon) * np.cos(lat2)
    x = np.cos(lat1) * np.sin(lat2) - np.sin(lat1) * np.cos(lat2) * np.cos(dlon)
    return np.mod(np.arctan2(y, x), 2.0 * np.pi)


def step_distances_m(lat_deg: ArrayLike, lon_deg: ArrayLike) -> NDArray[np.float64]:
    """Distances between consecutive positions of a track, m (one fewer than the positions)."""
    lat = np.asarray(lat_deg, dtype=np.float64)
    lon = np.asarray(lon_deg, dtype=np.float64)
    return haversine_m(lat[:-1], lon[:-1], lat[1:], lon[1:])


def step_bearings_rad(lat_deg: ArrayLike, lon_deg: ArrayLike) -> NDArray[np.float64]:
    """Initial bearings of the steps between consecutive positions, rad clockwise from north."""
    lat = np.asarray(lat_deg, dtype=np.float64)
    lon = np.asarray(lon_deg, dtype=np.float64)
    return initial_bearing_rad(lat[:-1], lon[:-1], lat[1:], lon[1:])


def wrap_angle_rad(angle_rad: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles into ``[0, 2π)``, rad."""
    return np.mod(np.asarray(angle_rad, dtype=np.float64), 2.0 * np.pi)


def heading_from_components(east: ArrayLike, north: ArrayLike) -> NDArray[np.float64]:
    """Heading, rad clockwise from north in ``[0, 2π)``, of the vector (east, north): how the
    route averages and interpolates headings (through unit vectors, never raw angles)."""
    return wrap_angle_rad(np.arctan2(east, north))
