"""The plan on the map: positions per plan row, or the route's finer track when the plan
folder has one.

A plan has a row every 50-125 m; on a mountain road the straight lines between those rows cut
the hairpins (on the bundled Mt. Tam climb the rows' polyline is 8 % shorter than the road).
So the plan folder also keeps the route's own positions (``track.csv``, one point every
~10 m, written beside ``plan.csv``), and the exports follow those, with the plan's time and
speed interpolated onto them by distance.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ebike_ocp.errors import InputError
from ebike_ocp.plan.plan import POSITION_COLUMNS, Plan

#: Columns of ``track.csv``.
TRACK_COLUMNS = ("distance_m", "lat_deg", "lon_deg", "elevation_m")


@dataclass(frozen=True)
class Track:
    """Points along the route with the plan's values there (SI units, positions in degrees).

    ``lat_deg, lon_deg, distance_m, elevation_m`` come from the route; ``time_s`` and
    ``v_mps`` are the plan's, interpolated by distance.
    """

    lat_deg: np.ndarray
    lon_deg: np.ndarray
    distance_m: np.ndarray
    elevation_m: np.ndarray
    time_s: np.ndarray
    v_mps: np.ndarray

    def position_at(self, distance_m: float) -> tuple[float, float]:
        """(lat, lon) in degrees at a distance along the track, m (linear between points)."""
        return (float(np.interp(distance_m, self.distance_m, self.lat_deg)),
                float(np.interp(distance_m, self.distance_m, self.lon_deg)))


def read_track(plan_dir: str | Path) -> pd.DataFrame | None:
    """``track.csv`` of a plan folder, or None when there is none.

    Raises:
        InputError: the file exists but is malformed.
    """
    p = Path(plan_dir)
    path = (p if p.is_dir() else p.parent) / "track.csv"
    if not path.is_file():
        return None
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
    missing = [c for c in TRACK_COLUMNS if c not in table]
    if missing:
        raise InputError(f"{path} lacks columns: {', '.join(missing)}")
    values = table[list(TRACK_COLUMNS)].to_numpy(dtype=float)
    if table.shape[0] < 2 or not np.all(np.isfinite(values)):
        raise InputError(f"{path}: needs two or more finite rows")
    if np.any(np.diff(table["distance_m"].to_numpy(dtype=float)) <= 0):
        raise InputError(f"{path}: distance must increase strictly")
    return table


def plan_track(plan: Plan, what: str, track: pd.DataFrame | None = None) -> Track:
    """The points an export draws: ``track`` (the route's, from ``track.csv``) when given,
    else the plan's rows; ``what`` names the export in the error.

    Raises:
        InputError: neither a track nor position columns in the plan (its route file had no
            latitude and longitude, or the plan predates them).
    """
    t, v, d = plan.column("time_s"), plan.column("v_mps"), plan.column("distance_m")
    if track is not None:
        x = track["distance_m"].to_numpy(dtype=float)
        if abs(x[-1] - d[-1]) > 1e-3 * max(d[-1], 1.0) + 1.0:
            raise InputError(
                f"{what}: track.csv ends at {x[-1]:.0f} m but the plan at {d[-1]:.0f} m"
                " (they are not of the same route)"
            )
        return Track(lat_deg=track["lat_deg"].to_numpy(dtype=float),
                     lon_deg=track["lon_deg"].to_numpy(dtype=float), distance_m=x,
                     elevation_m=track["elevation_m"].to_numpy(dtype=float),
                     time_s=np.interp(x, d, t), v_mps=np.interp(x, d, v))
    if not all(c in plan.table for c in POSITION_COLUMNS):
        raise InputError(
            f"{what} needs positions, and this plan has none (its route file has no latitude"
            " and longitude, or the plan predates them: compute it again)"
        )
    lat, lon = plan.column("lat_deg"), plan.column("lon_deg")
    if not (np.all(np.isfinite(lat)) and np.all(np.isfinite(lon))):
        raise InputError(f"{what}: the plan's positions hold NaN or infinite values")
    return Track(lat_deg=lat, lon_deg=lon, distance_m=d,
                 elevation_m=plan.column("elevation_m"), time_s=t, v_mps=v)
