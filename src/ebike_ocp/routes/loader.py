"""``load_route``: read a route file (GPX, CSV, TCX, FIT) or a bundled route into a Route."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, cast

from ebike_ocp.errors import InputError
from ebike_ocp.routes import cache
from ebike_ocp.routes.bundled import resolve_route_path
from ebike_ocp.routes.route import Route

if TYPE_CHECKING:
    from ebike_ocp.routes.readers import RawTrack

#: The readers' names in ``ebike_ocp.routes.readers`` by lower-case file suffix,
#: ``read_<suffix>`` (imported only on a cache miss: a cached route loads without them,
#: :mod:`ebike_ocp.routes.cache`).
READER_NAMES: dict[str, str] = {f".{kind}": f"read_{kind}" for kind in ("gpx", "csv", "tcx",
                                                                        "fit")}


def reader_for(suffix: str) -> Callable[[Path], RawTrack]:
    """The reader of files ending in ``suffix`` (one of :data:`READER_NAMES`)."""
    from ebike_ocp.routes import readers

    return cast("Callable[[Path], RawTrack]", getattr(readers, READER_NAMES[suffix]))


def load_route(
    path: str | os.PathLike[str], *, step_m: float = 10.0, smoothing_window_m: float = 100.0
) -> Route:
    """Load a route from a file or a bundled route name.

    Args:
        path: a ``.gpx``, ``.csv``, ``.tcx`` or ``.fit`` file (or one of them gzipped,
            ``.fit.gz``), or the name of a bundled route
            (``"mt-tam-century"``) when no such file exists.
        step_m: spacing of the uniform distance grid, m (the grid has ``ceil(L / step_m)``
            equal intervals and ends exactly at the route length L).
        smoothing_window_m: length of the centred moving average of the elevation, m (0: none).

    Raises:
        InputError: the file is missing, of an unsupported type, malformed, or unusable (fewer
            than two track points, no or too little elevation data); or a bad parameter.
    """
    if not (isinstance(step_m, int | float) and math.isfinite(step_m) and step_m > 0.0):
        raise InputError(f"route step must be a positive number of metres, got {step_m!r}")
    if not (
        isinstance(smoothing_window_m, int | float)
        and math.isfinite(smoothing_window_m)
        and smoothing_window_m >= 0.0
    ):
        raise InputError(
            f"smoothing window must be a non-negative number of metres, got {smoothing_window_m!r}"
        )
    file, name = resolve_route_path(path)
    gzipped = file.suffix.lower() == ".gz"
    suffix = Path(file.stem).suffix.lower() if gzipped else file.suffix.lower()
    if suffix not in READER_NAMES:
        kind = f"{suffix or '(none)'}.gz" if gzipped else (suffix or "(none)")
        raise InputError(
            f"{file}: unsupported route file type {kind!r};"
            f" supported: {', '.join(sorted(READER_NAMES))} (or any of them gzip-compressed, .gz)"
        )
    key = _key(file, name, float(step_m), float(smoothing_window_m))
    hit = cache.cached_route(key) if key is not None else None
    if hit is not None:
        return hit
    route = _read(file, suffix, gzipped, name, float(step_m), float(smoothing_window_m))
    if key is not None:
        cache.store_route(key, route)
    return route


def _key(file: Path, name: str, step_m: float, smoothing_window_m: float) -> str | None:
    """The route cache's key for this load, None if the cache is off or the file unreadable
    (the reader then says why)."""
    if cache.cache_dir() is None:
        return None
    try:
        return cache.cache_key(file, name=name, step_m=step_m,
                               smoothing_window_m=smoothing_window_m)
    except OSError:
        return None


def _read(file: Path, suffix: str, gzipped: bool, name: str, step_m: float,
          smoothing_window_m: float) -> Route:
    """Read ``file`` and run the route pipeline on it (no cache)."""
    from ebike_ocp.routes.pipeline import build_route
    from ebike_ocp.routes.readers.compressed import read_gzipped

    reader = reader_for(suffix)
    raw = read_gzipped(file, reader) if gzipped else reader(file)
    return build_route(raw, name=name, source=str(file), step_m=step_m,
                       smoothing_window_m=smoothing_window_m)
