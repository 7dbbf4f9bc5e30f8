"""The route cache: a hit is the route the pipeline builds, and nothing stale is ever read."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.routes import cache, load_route
from ebike_ocp.routes.bundled import bundled_route_path


@pytest.fixture()
def cache_in(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("EBIKE_OCP_CACHE_DIR", str(folder))
    return folder / "routes"


@pytest.fixture()
def gpx(tmp_path: Path) -> Path:
    path = tmp_path / "century.gpx"
    shutil.copy(bundled_route_path("mt-tam-century"), path)
    return path


def _same(a, b) -> None:
    assert (a.name, a.source, a.notes) == (b.name, b.source, b.notes)
    for k in ("distance_m", "elevation_m", "heading_rad", "lat_deg", "lon_deg"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))


def test_a_hit_is_the_pipelines_route(cache_in: Path, gpx: Path,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    first = load_route(gpx)
    assert len(list(cache_in.glob("*.npz"))) == 1
    from ebike_ocp.routes import loader

    def no_read(*args: object, **kwargs: object) -> None:
        raise AssertionError("read the file again")

    monkeypatch.setattr(loader, "_read", no_read)
    again = load_route(gpx)  # from the cache: the reader is never called
    _same(first, again)
    assert not again.elevation_m.flags.writeable


def test_a_changed_file_or_setting_is_read_again(cache_in: Path, gpx: Path) -> None:
    first = load_route(gpx)
    coarser = load_route(gpx, step_m=20.0)
    assert len(coarser.distance_m) < len(first.distance_m)
    text = gpx.read_text()
    gpx.write_text(text.replace("<ele>", "<ele>1", 1))  # one point's elevation changed
    changed = load_route(gpx)
    assert not np.array_equal(changed.elevation_m, first.elevation_m)
    assert len(list(cache_in.glob("*.npz"))) == 3


def test_a_broken_entry_is_passed_over_and_replaced(cache_in: Path, gpx: Path) -> None:
    first = load_route(gpx)
    (entry,) = cache_in.glob("*.npz")
    entry.write_bytes(b"not an npz")
    _same(load_route(gpx), first)  # read again from the file ...
    _same(cache.cached_route(entry.stem), first)  # ... and stored again


def test_off_and_unwritable_caches_change_nothing(tmp_path: Path, gpx: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("EBIKE_OCP_CACHE_DIR", "off")
    assert cache.cache_dir() is None
    plain = load_route(gpx)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("EBIKE_OCP_CACHE_DIR", str(blocker))  # a file where a folder should be
    _same(load_route(gpx), plain)


def test_the_key_covers_the_loaders_sources(gpx: Path) -> None:
    key = cache.cache_key(gpx, name="x", step_m=10.0, smoothing_window_m=100.0)
    assert key != cache.cache_key(gpx, name="x", step_m=10.0, smoothing_window_m=50.0)
    assert len(cache.sources_digest()) == 64


def test_the_cache_keeps_the_entries_used_last(cache_in: Path, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    monkeypatch.setattr(cache, "MAX_ENTRIES", 3)
    src = (Path(__file__).resolve().parents[2] / "routes" / "mt_tam_climb.csv").read_text()
    files, entries = [], []
    for i in range(4):  # four route files: four entries, one over the bound
        path = tmp_path / f"climb{i}.csv"
        path.write_text(f"# copy {i}\n" + src)
        files.append(path)
    for i, path in enumerate(files[:3]):  # stored a day apart, long ago
        before = set(cache_in.glob("*.npz"))
        load_route(path)
        (entry,) = set(cache_in.glob("*.npz")) - before
        os.utime(entry, (1e9 + 86400 * i, 1e9 + 86400 * i))
        entries.append(entry)
    load_route(files[0])  # a hit: the first entry is used now, the second is the oldest
    assert entries[0].stat().st_mtime > 1.5e9  # now, not 2001
    load_route(files[3])  # a fourth entry: the one used longest ago goes
    left = set(cache_in.glob("*.npz"))
    assert len(left) == 3 and entries[1] not in left
    assert {entries[0], entries[2]} <= left
