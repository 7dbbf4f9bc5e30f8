"""The :class:`Route`: an elevation and heading profile on a uniform distance grid."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ebike_ocp.errors import InputError
from ebike_ocp.routes.geo import heading_from_components, wrap_angle_rad
from ebike_ocp.routes.smoothing import (
    first_not_increasing,
    moving_average,
    positive_rise,
    uniform_grid,
)

#: Relative tolerance on the uniformity of the distance grid.
_UNIFORM_RTOL = 1e-6


def _as_readonly(values: ArrayLike) -> NDArray[np.float64]:
    arr = np.array(values, dtype=np.float64, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Route:
    """A route as the optimiser sees it: smoothed elevation and heading at uniform distance nodes.

    Attributes:
        name: short name of the route.
        distance_m: node distances from the start, m; float64, starts at 0, strictly increasing,
            uniform step.
        elevation_m: smoothed elevation at each node, m.
        heading_rad: direction of travel at each node, rad clockwise from north in ``[0, 2π)``
            (0 everywhere when the source had no positions).
        source: the file the route was read from, or a description of a synthetic route.
        notes: what the loader did to the data, one sentence each.
        lat_deg, lon_deg: position of each node, degrees (WGS84), interpolated along the track
            from the file's points; None when the source had no positions (a distance /
            elevation table, a synthetic profile). Kept so a plan can be put on a map.

    The arrays are read-only copies. Instances compare by identity (``eq=False``: element-wise
    array comparison has no single truth value).
    """

    name: str
    distance_m: NDArray[np.float64]
    elevation_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]
    source: str
    notes: tuple[str, ...] = field(default=())
    lat_deg: NDArray[np.float64] | None = None
    lon_deg: NDArray[np.float64] | None = None
    wind_east_mps: NDArray[np.float64] | None = None
    wind_north_mps: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        """Validate the arrays and freeze read-only float64 copies of them."""
        d = _as_readonly(self.distance_m)
        e = _as_readonly(self.elevation_m)
        h = _as_readonly(wrap_angle_rad(self.heading_rad))
        if d.ndim != 1 or d.size < 2:
            raise InputError(f"route {self.name!r}: needs at least two distance nodes")
        if e.shape != d.shape or h.shape != d.shape:
            raise InputError(
                f"route {self.name!r}: distance, elevation and heading must have the same length"
                f" ({d.size}, {e.size}, {h.size})"
            )
        for label, arr in (("distance", d), ("elevation", e), ("heading", h)):
            if not np.all(np.isfinite(arr)):
                raise InputError(f"route {self.name!r}: {label} contains NaN or infinity")
        if d[0] != 0.0:
            raise InputError(f"route {self.name!r}: distance must start at 0 m, got {d[0]} m")
        steps = np.diff(d)
        if np.any(steps <= 0.0):
            raise InputError(f"route {self.name!r}: distance must be strictly increasing")
        if not np.allclose(steps, steps[0], rtol=_UNIFORM_RTOL, atol=0.0):
            raise InputError(f"route {self.name!r}: distance nodes must be uniformly spaced")
        object.__setattr__(self, "distance_m", d)
        object.__setattr__(self, "elevation_m", e)
        object.__setattr__(self, "heading_rad", h)
        object.__setattr__(self, "notes", tuple(str(n) for n in self.notes))
        self._freeze_positions(d.size)
        self._freeze_wind(d.size)

    def _freeze_wind(self, n: int) -> None:
        if (self.wind_east_mps is None) != (self.wind_north_mps is None):
            raise InputError(f"route {self.name!r}: the wind's east and north components come "
                             "together")
        if self.wind_east_mps is None or self.wind_north_mps is None:
            return
        east, north = _as_readonly(self.wind_east_mps), _as_readonly(self.wind_north_mps)
        if east.shape != (n,) or north.shape != (n,) or not (
                np.all(np.isfinite(east)) and np.all(np.isfinite(north))):
            raise InputError(f"route {self.name!r}: one finite wind per node needed")
        object.__setattr__(self, "wind_east_mps", east)
        object.__setattr__(self, "wind_north_mps", north)

    @property
    def has_wind(self) -> bool:
        """Whether the route carries a wind field (:attr:`wind_east_mps`)."""
        return self.wind_east_mps is not None

    def with_wind(self, east_mps: ArrayLike | None, north_mps: ArrayLike | None) -> Route:
        """The same route with the wind at rider height at each node (None: none)."""
        return dataclasses.replace(self, wind_east_mps=east_mps, wind_north_mps=north_mps)

    def segment_means(self, values: ArrayLike, nodes_m: ArrayLike) -> NDArray[np.float64]:
        """Mean of per-node ``values`` (linearly interpolated) over each interval between
        consecutive ``nodes_m``; ``len(nodes_m) - 1`` values."""
        nodes = self._check_nodes(nodes_m)
        v = np.asarray(values, dtype=np.float64)
        return np.diff(self._integral_at(v, nodes)) / np.diff(nodes)

    def _freeze_positions(self, n: int) -> None:
        """Check and freeze the optional positions (both or neither, one per node, in range)."""
        if (self.lat_deg is None) != (self.lon_deg is None):
            raise InputError(f"route {self.name!r}: latitude and longitude come together")
        if self.lat_deg is None or self.lon_deg is None:
            return
        lat, lon = _as_readonly(self.lat_deg), _as_readonly(self.lon_deg)
        if lat.shape != (n,) or lon.shape != (n,):
            raise InputError(
                f"route {self.name!r}: one latitude and longitude per node needed ({n} nodes,"
                f" {lat.size} latitudes, {lon.size} longitudes)"
            )
        if not (np.all(np.isfinite(lat)) and np.all(np.isfinite(lon))
                and np.all(np.abs(lat) <= 90.0) and np.all(np.abs(lon) <= 180.0)):
            raise InputError(f"route {self.name!r}: positions must be finite, in degrees")
        object.__setattr__(self, "lat_deg", lat)
        object.__setattr__(self, "lon_deg", lon)

    # ------------------------------------------------------------------ properties
    @property
    def total_distance_m(self) -> float:
        """Length of the route, m."""
        return float(self.distance_m[-1])

    @property
    def step_m(self) -> float:
        """Spacing of the distance nodes, m."""
        return float(self.distance_m[1] - self.distance_m[0])

    @property
    def n_nodes(self) -> int:
        """Number of distance nodes."""
        return int(self.distance_m.size)

    @property
    def has_positions(self) -> bool:
        """Whether every node has a latitude and longitude."""
        return self.lat_deg is not None

    @property
    def climbing_m(self) -> float:
        """Total climbing: the sum of the rises between consecutive nodes, m."""
        return positive_rise(self.elevation_m)

    @property
    def descent_m(self) -> float:
        """Total descent: the sum of the drops between consecutive nodes (positive), m."""
        return positive_rise(-self.elevation_m)

    # ------------------------------------------------------------------ interpolation
    def elevation_at(self, distance_m: ArrayLike) -> NDArray[np.float64]:
        """Elevation at the given distances, m, by linear interpolation (ends held outside)."""
        return np.interp(np.asarray(distance_m, dtype=np.float64), self.distance_m,
                         self.elevation_m)

    def position_at(
        self, distance_m: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Latitude and longitude (degrees) at the given distances, by linear interpolation.

        Linear in degrees is exact enough between nodes a few metres apart (the error is of
        the order of the step squared over the Earth's radius). Raises InputError on a route
        without positions.
        """
        if self.lat_deg is None or self.lon_deg is None:
            raise InputError(f"route {self.name!r} has no positions (its source had none)")
        x = np.asarray(distance_m, dtype=np.float64)
        return (np.interp(x, self.distance_m, self.lat_deg),
                np.interp(x, self.distance_m, self.lon_deg))

    def heading_at(self, distance_m: ArrayLike) -> NDArray[np.float64]:
        """Heading at the given distances, rad clockwise from north in ``[0, 2π)``.

        The unit vector (sin, cos) of the heading is interpolated linearly, so the interpolation
        between 350° and 10° passes through 0°, not 180°.
        """
        x = np.asarray(distance_m, dtype=np.float64)
        east = np.interp(x, self.distance_m, np.sin(self.heading_rad))
        north = np.interp(x, self.distance_m, np.cos(self.heading_rad))
        return heading_from_components(east, north)

    def _integral_at(self, values: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray:
        """Exact integral from 0 to ``x`` (m) of the piecewise-linear interpolant of ``values``."""
        d = self.distance_m
        h = np.diff(d)
        cumulative = np.concatenate(([0.0], np.cumsum(0.5 * h * (values[:-1] + values[1:]))))
        xc = np.clip(x, d[0], d[-1])
        i = np.clip(np.searchsorted(d, xc, side="right") - 1, 0, d.size - 2)
        t = xc - d[i]
        slope = (values[i + 1] - values[i]) / h[i]
        inside = cumulative[i] + values[i] * t + 0.5 * slope * t * t
        # beyond the ends the end values are held
        return inside + np.where(x > d[-1], (x - d[-1]) * values[-1], 0.0) + np.where(
            x < d[0], (x - d[0]) * values[0], 0.0
        )

    @staticmethod
    def _check_nodes(nodes_m: ArrayLike) -> NDArray[np.float64]:
        nodes = np.asarray(nodes_m, dtype=np.float64)
        if nodes.ndim != 1 or nodes.size < 2:
            raise InputError("segment nodes: need at least two distances")
        if not np.all(np.isfinite(nodes)) or np.any(np.diff(nodes) <= 0.0):
            raise InputError("segment nodes: distances must be finite and strictly increasing")
        return nodes

    def segment_grades(self, nodes_m: ArrayLike) -> NDArray[np.float64]:
        """Mean grade (rise / run, fraction) of each interval between consecutive nodes (m).

        Returns ``len(nodes_m) - 1`` values; exact for the linearly interpolated profile.
        """
        nodes = self._check_nodes(nodes_m)
        elev = self.elevation_at(nodes)
        return np.diff(elev) / np.diff(nodes)

    def segment_headings(self, nodes_m: ArrayLike) -> NDArray[np.float64]:
        """Mean heading of each interval between consecutive nodes (m), rad clockwise from north.

        The direction of the mean unit vector over the interval (exact integral of the linearly
        interpolated components). Returns ``len(nodes_m) - 1`` values in ``[0, 2π)``.
        """
        nodes = self._check_nodes(nodes_m)
        east = np.diff(self._integral_at(np.sin(self.heading_rad), nodes))
        north = np.diff(self._integral_at(np.cos(self.heading_rad), nodes))
        return heading_from_components(east, north)

    # ------------------------------------------------------------------ statistics
    def _window_rises(self, window_m: float) -> NDArray[np.float64]:
        if not (window_m > 0.0 and math.isfinite(window_m)):
            raise InputError(f"grade window must be positive, got {window_m!r} m")
        length = self.total_distance_m
        if window_m >= length:
            return np.array([(self.elevation_m[-1] - self.elevation_m[0]) / length])
        starts = self.distance_m[self.distance_m <= length - window_m + 1e-9 * length]
        ends = np.minimum(starts + window_m, length)
        return (self.elevation_at(ends) - self.elevation_at(starts)) / window_m

    def max_grade(self, window_m: float = 200.0) -> float:
        """Steepest mean rise over any ``window_m`` metres starting at a node (fraction).

        0.136 means 13.6 %. A route shorter than the window gives its overall grade.
        """
        return float(np.max(self._window_rises(window_m)))

    def min_grade(self, window_m: float = 200.0) -> float:
        """Steepest mean descent over ``window_m`` metres starting at a node (fraction, <= 0 on
        any route that goes down somewhere)."""
        return float(np.min(self._window_rises(window_m)))

    def summary(self) -> dict[str, Any]:
        """JSON-ready description: lengths in m, grades as fractions over 200 m windows."""
        return {
            "name": self.name,
            "source": self.source,
            "distance_m": self.total_distance_m,
            "climbing_m": self.climbing_m,
            "descent_m": self.descent_m,
            "max_grade": self.max_grade(200.0),
            "min_grade": self.min_grade(200.0),
            "elevation_min_m": float(np.min(self.elevation_m)),
            "elevation_max_m": float(np.max(self.elevation_m)),
            "n_nodes": self.n_nodes,
            "step_m": self.step_m,
            "notes": list(self.notes),
        }

    # ------------------------------------------------------------------ construction
    def resample(self, step_m: float) -> Route:
        """The same route on ``N = ceil(L / step_m)`` equal intervals of ``L / N`` m.

        Elevation and positions are interpolated linearly, heading via its unit vector. The
        grid ends exactly at the route's length.
        """
        if not (step_m > 0.0 and math.isfinite(step_m)):
            raise InputError(f"route {self.name!r}: step must be positive, got {step_m!r} m")
        grid = uniform_grid(self.total_distance_m, step_m)
        lat, lon = self.position_at(grid) if self.has_positions else (None, None)
        east, north = ((np.interp(grid, self.distance_m, self.wind_east_mps),
                        np.interp(grid, self.distance_m, self.wind_north_mps))
                       if self.wind_east_mps is not None and self.wind_north_mps is not None
                       else (None, None))
        return dataclasses.replace(
            self,
            distance_m=grid,
            elevation_m=self.elevation_at(grid),
            heading_rad=self.heading_at(grid),
            lat_deg=lat,
            lon_deg=lon,
            wind_east_mps=east,
            wind_north_mps=north,
        )

    @classmethod
    def from_profile(
        cls,
        distance_m: ArrayLike,
        elevation_m: ArrayLike,
        *,
        name: str = "synthetic",
        heading_rad: ArrayLike | None = None,
        step_m: float = 10.0,
        smoothing_window_m: float = 0.0,
    ) -> Route:
        """Build a route from a distance / elevation profile (e.g. a synthetic one in tests).

        Args:
            distance_m: increasing distances, m; shifted to start at 0.
            elevation_m: elevation at each distance, m.
            heading_rad: heading at each distance, rad clockwise from north (default 0, north).
            step_m: spacing of the uniform grid the profile is interpolated onto, m.
            smoothing_window_m: length of the centred moving average applied on that grid, m
                (0: none).

        Raises:
            InputError: fewer than two points, NaN / infinite values, mismatched lengths, or
                distances that do not strictly increase.
        """
        d = np.asarray(distance_m, dtype=np.float64).ravel()
        e = np.asarray(elevation_m, dtype=np.float64).ravel()
        if d.size < 2:
            raise InputError(f"profile {name!r}: needs at least two points, got {d.size}")
        if e.size != d.size:
            raise InputError(
                f"profile {name!r}: {d.size} distances but {e.size} elevations"
            )
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(e))):
            raise InputError(f"profile {name!r}: distance or elevation contains NaN or infinity")
        i = first_not_increasing(d)
        if i is not None:
            raise InputError(
                f"profile {name!r}: distance not strictly increasing at point {i}"
                f" ({d[i]} m after {d[i - 1]} m)"
            )
        if heading_rad is None:
            h = np.zeros_like(d)
        else:
            h = np.asarray(heading_rad, dtype=np.float64).ravel()
            if h.size != d.size or not np.all(np.isfinite(h)):
                raise InputError(
                    f"profile {name!r}: heading must be finite with one value per point"
                )
        if not (step_m > 0.0 and math.isfinite(step_m)):
            raise InputError(f"profile {name!r}: step must be positive, got {step_m!r} m")
        d = d - d[0]
        grid = uniform_grid(float(d[-1]), step_m)
        elev = moving_average(np.interp(grid, d, e), float(grid[1]), smoothing_window_m)
        east = np.interp(grid, d, np.sin(h))
        north = np.interp(grid, d, np.cos(h))
        heading = heading_from_components(east, north)
        return cls(
            name=name,
            distance_m=grid,
            elevation_m=elev,
            heading_rad=heading,
            source=f"synthetic profile of {d.size} points",
            notes=(),
        )
