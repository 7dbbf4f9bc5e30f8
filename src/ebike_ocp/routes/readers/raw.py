"""The raw points a reader returns, in file order, before any processing."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass
class RawTrack:
    """Points of a route file in file order (never sorted by time).

    Attributes:
        elevation_m: elevation of each point, m; NaN where the file has none (0 is a value).
        lat_deg, lon_deg: position of each point, degrees (WGS84), or None when the file has no
            positions (a distance / elevation table).
        distance_m: distance of each point from the start given by the file, m, or None. Used
            instead of positions when ``distance_is_authoritative`` or when there are no
            positions.
        part: index of the track / segment / lap each point belongs to (non-decreasing).
        part_kind: what a part is, for notes ("track", "track segment", "lap", "session").
        notes: what the reader did (skipped points, chose a part of the file, ...).
        distance_is_authoritative: the file's distance column is the user's statement of the
            distance (CSV), rather than a device's odometer (FIT, TCX).
    """

    elevation_m: NDArray[np.float64]
    lat_deg: NDArray[np.float64] | None = None
    lon_deg: NDArray[np.float64] | None = None
    distance_m: NDArray[np.float64] | None = None
    part: NDArray[np.int64] | None = None
    part_kind: str = "track segment"
    notes: list[str] = field(default_factory=list)
    distance_is_authoritative: bool = False

    @property
    def n_points(self) -> int:
        """Number of points."""
        return int(self.elevation_m.size)

    @property
    def has_positions(self) -> bool:
        """Whether every point has a latitude and longitude."""
        return self.lat_deg is not None and self.lon_deg is not None


def float_or_nan(value: object) -> float:
    """``float(value)``, NaN for None."""
    # (the ignore below: value is any field of a file: float() raises on what it cannot read)
    return float("nan") if value is None else float(value)  # type: ignore[arg-type]
