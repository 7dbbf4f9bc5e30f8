"""A cache of loaded routes: a route file read, despiked, smoothed and resampled once, then
loaded from an ``.npz`` until the file or the loader's code changes.

A rider's what-if loop plans the same route again and again; on the bundled century the
GPX parse and the pipeline are 0.28 s of every run, and their imports (the readers, gpxpy)
0.1 s more; a cache hit is about 5 ms. The key is the file's bytes (SHA-256), the grid step,
the smoothing window and a digest of this package's sources, so a changed file, setting or
loader never reads a stale route. Writes are atomic (a reader never sees half a file) and a
cache that cannot be read or written is passed over: it is an optimisation, never an error.

Where: ``$EBIKE_OCP_CACHE_DIR``, else ``$XDG_CACHE_HOME/ebike-ocp``, else
``~/.cache/ebike-ocp``, in ``routes/``. ``EBIKE_OCP_CACHE_DIR=off`` turns it off. The folder
keeps the :data:`MAX_ENTRIES` entries used last (a hit marks its entry used); older ones are
deleted when a new one is stored, so a changed loader or many routes never fill a disk.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ebike_ocp.routes.route import Route

#: Bumped when the cached layout changes (the sources' digest covers the loader's logic).
CACHE_FORMAT = 1
OFF_VALUES = ("off", "0", "no", "")
#: Entries kept (the last used): each is a few hundred kB (the century's 0.5 MB).
MAX_ENTRIES = 64
_ARRAYS = ("distance_m", "elevation_m", "heading_rad", "lat_deg", "lon_deg")


def cache_dir() -> Path | None:
    """The route cache's folder (not created), or None when the cache is off."""
    env = os.environ.get("EBIKE_OCP_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in OFF_VALUES else Path(env) / "routes"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "ebike-ocp" / "routes"


@functools.cache
def sources_digest() -> str:
    """SHA-256 of the route package's Python sources (the readers and the pipeline)."""
    h = hashlib.sha256(str(CACHE_FORMAT).encode())
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_key(file: Path, *, name: str, step_m: float, smoothing_window_m: float) -> str:
    """The cache entry's name for ``file`` loaded with these settings."""
    h = hashlib.sha256(file.read_bytes())
    h.update(json.dumps([name, str(file), repr(float(step_m)), repr(float(smoothing_window_m)),
                         sources_digest()]).encode())
    return h.hexdigest()


def cached_route(key: str) -> Route | None:
    """The route stored under ``key``, or None (no entry, the cache off or unreadable)."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        with np.load(folder / f"{key}.npz", allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: (z[k] if k in z.files else None) for k in _ARRAYS}
    except (OSError, ValueError, KeyError, json.JSONDecodeError):
        return None
    with contextlib.suppress(OSError):  # used now: the last to be pruned
        os.utime(folder / f"{key}.npz")
    return Route(name=meta["name"], source=meta["source"], notes=tuple(meta["notes"]),
                 **arrays)


def store_route(key: str, route: Route) -> None:
    """Store ``route`` under ``key`` (atomically; any failure is passed over)."""
    folder = cache_dir()
    if folder is None:
        return
    from ebike_ocp.io.atomic import write_with_atomic

    meta = json.dumps({"name": route.name, "source": route.source,
                       "notes": list(route.notes)})
    arrays = {k: getattr(route, k) for k in _ARRAYS if getattr(route, k) is not None}
    try:
        write_with_atomic(folder / f"{key}.npz",
                          lambda fh: np.savez(fh, meta=np.array(meta), **arrays))
    except OSError:
        return
    prune(folder, MAX_ENTRIES)


def prune(folder: Path, keep: int = MAX_ENTRIES) -> None:
    """Delete all but the ``keep`` entries of ``folder`` used last (by modification time;
    failures are passed over: another run may be pruning too)."""
    try:
        entries = [(e.stat().st_mtime, e.path) for e in os.scandir(folder)
                   if e.name.endswith(".npz") and e.is_file()]
    except OSError:
        return
    for _, path in sorted(entries, reverse=True)[keep:]:
        with contextlib.suppress(OSError):
            os.unlink(path)
