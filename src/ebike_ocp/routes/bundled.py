"""Route files shipped with the package (the top-level ``routes/`` folder of the repository).

Installed, they are the package data of ``ebike_ocp.bundled_routes``; from a source tree (with
``PYTHONPATH=src``) they are found in ``<repository>/routes``.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from ebike_ocp.errors import InputError

#: Bundled route names and their file names.
BUNDLED_ROUTES: dict[str, str] = {
    "mt-tam-century": "mt_tam_century_2014.gpx",
    "mt-tam-climb": "mt_tam_climb.csv",
}
#: The default route: the Mt. Tam almost-century (151.8 km, about 3000 m of climbing).
DEFAULT_ROUTE = "mt-tam-century"


def bundled_routes_dir() -> Path:
    """Folder holding the bundled route files."""
    try:
        root = importlib.resources.files("ebike_ocp.bundled_routes")
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[3] / "routes"
    if isinstance(root, Path):
        return root
    return Path(str(root))


def bundled_route_path(name: str) -> Path:
    """Path of the bundled route called ``name``.

    Raises:
        InputError: ``name`` is not a bundled route (the message lists the known names), or its
            file is missing from the installation.
    """
    if name not in BUNDLED_ROUTES:
        raise InputError(
            f"unknown bundled route {name!r}; known routes: {', '.join(sorted(BUNDLED_ROUTES))}"
        )
    path = bundled_routes_dir() / BUNDLED_ROUTES[name]
    if not path.is_file():
        raise InputError(f"bundled route {name!r}: file {path} is missing from the installation")
    return path


def write_section_csv(
    source: Path, start_m: float, end_m: float, out: Path, *, comments: tuple[str, ...] = ()
) -> int:
    """Cut the raw points between ``start_m`` and ``end_m`` (m along the track) into a CSV.

    The points of ``source`` are read in file order, repeated positions dropped, and the
    haversine distance accumulated; the points with ``start_m <= distance <= end_m`` are written
    as ``distance_m,lat,lon,elevation_m`` with the distance re-zeroed and the raw (unsmoothed)
    elevation. This is how ``routes/mt_tam_climb.csv`` was made. Returns the number of rows.
    """
    import numpy as np

    from ebike_ocp.routes.geo import step_distances_m
    from ebike_ocp.routes.loader import READERS
    from ebike_ocp.routes.readers.csv import write_csv

    raw = READERS[source.suffix.lower()](source)
    if raw.lat_deg is None or raw.lon_deg is None:
        raise InputError(f"{source}: has no positions to cut a section from")
    steps = step_distances_m(raw.lat_deg, raw.lon_deg)
    keep = np.concatenate(([True], steps > 1e-3))
    lat, lon, ele = raw.lat_deg[keep], raw.lon_deg[keep], raw.elevation_m[keep]
    distance = np.concatenate(([0.0], np.cumsum(steps[keep[1:]])))
    sel = (distance >= start_m) & (distance <= end_m) & np.isfinite(ele)
    if sel.sum() < 2:
        raise InputError(f"{source}: fewer than two points between {start_m} m and {end_m} m")
    write_csv(out, distance[sel] - distance[sel][0], ele[sel], lat[sel], lon[sel],
              comments=comments)
    return int(sel.sum())
