"""Property-based tests (hypothesis) of the CSV parser, resampling, smoothing and Route."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebike_ocp.errors import InputError
from ebike_ocp.routes import Route
from ebike_ocp.routes.readers.csv import read_csv, write_csv
from ebike_ocp.routes.smoothing import (
    hampel_despike,
    moving_average,
    positive_rise,
    resample_linear,
    uniform_grid,
    window_samples,
)

SETTINGS = settings(max_examples=60, deadline=None)


@st.composite
def profiles(draw: st.DrawFn, min_points: int = 2, max_points: int = 60) -> tuple:
    """Strictly increasing distances (m) and finite elevations (m)."""
    n = draw(st.integers(min_points, max_points))
    steps = draw(st.lists(st.floats(0.5, 500.0), min_size=n - 1, max_size=n - 1))
    start = draw(st.floats(0.0, 1000.0))
    distance = start + np.concatenate(([0.0], np.cumsum(steps)))
    elevation = np.asarray(draw(st.lists(st.floats(-400.0, 4000.0), min_size=n, max_size=n)))
    return distance, elevation


@SETTINGS
@given(profiles(), st.booleans())
def test_csv_round_trip(profile: tuple, with_positions: bool) -> None:
    distance, elevation = profile
    distance = np.round(distance - distance[0], 3)
    elevation = np.round(elevation, 2)
    lat = np.linspace(45.0, 45.1, distance.size) if with_positions else None
    lon = np.linspace(7.0, 7.05, distance.size) if with_positions else None
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.csv"
        write_csv(path, distance, elevation, lat, lon, comments=("test",))
        raw = read_csv(path)
    assert raw.distance_m is not None
    np.testing.assert_allclose(raw.distance_m, distance, atol=1e-3)
    np.testing.assert_allclose(raw.elevation_m, elevation, atol=1e-2)
    assert raw.has_positions == with_positions


@SETTINGS
@given(
    profiles(min_points=3, max_points=20),
    st.data(),
    st.sampled_from(["abc", "", "nan", "inf", "1,5", "--1", "0x1g"]),
)
def test_csv_bad_cell_names_its_line(profile: tuple, data: st.DataObject, bad: str) -> None:
    distance, elevation = profile
    row = data.draw(st.integers(0, distance.size - 1))
    lines = ["distance_m,elevation_m"]
    for k in range(distance.size):
        ele = f'"{bad}"' if k == row else repr(float(elevation[k]))
        lines.append(f"{float(distance[k])!r},{ele}")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.csv"
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        with pytest.raises(InputError, match=f"line {row + 2}:"):
            read_csv(path)


@SETTINGS
@given(profiles(min_points=3, max_points=20), st.data())
def test_csv_non_increasing_distance_refused(profile: tuple, data: st.DataObject) -> None:
    distance, elevation = profile
    row = data.draw(st.integers(1, distance.size - 1))
    distance = distance.copy()
    distance[row] = distance[row - 1] - data.draw(st.floats(0.0, 100.0))
    text = "distance_m,elevation_m\n" + "".join(
        f"{float(d)!r},{float(e)!r}\n" for d, e in zip(distance, elevation, strict=True)
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.csv"
        path.write_text(text, encoding="utf-8")
        with pytest.raises(InputError, match=f"line {row + 2}: distance_m"):
            read_csv(path)


@SETTINGS
@given(st.floats(0.01, 1e6), st.floats(0.01, 1e4))
def test_uniform_grid(length: float, step: float) -> None:
    step = max(step, length / 1e5)  # keep the grid small
    grid = uniform_grid(length, step)
    n = grid.size - 1
    assert grid[0] == 0.0
    assert grid[-1] == length
    assert np.all(np.diff(grid) > 0.0)
    assert n == max(1, math.ceil(length / step - 1e-9))
    np.testing.assert_allclose(np.diff(grid), length / n, rtol=1e-9)


@SETTINGS
@given(profiles(), st.floats(1.0, 200.0))
def test_resample_never_adds_climbing(profile: tuple, step: float) -> None:
    distance, elevation = profile
    grid = uniform_grid(float(distance[-1] - distance[0]), step) + distance[0]
    values = resample_linear(distance, elevation, grid)
    assert np.all(np.isfinite(values))
    assert positive_rise(values) <= positive_rise(elevation) + 1e-6


@SETTINGS
@given(st.lists(st.floats(-1000.0, 5000.0), min_size=1, max_size=300), st.floats(0.5, 50.0),
       st.floats(0.0, 1000.0))
def test_moving_average(values: list[float], step: float, window: float) -> None:
    arr = np.asarray(values)
    out = moving_average(arr, step, window)
    assert out.shape == arr.shape
    assert np.all(np.isfinite(out))
    assert positive_rise(out) <= positive_rise(arr) + 1e-6
    assert positive_rise(-out) <= positive_rise(-arr) + 1e-6
    assert out.min() >= arr.min() - 1e-9
    assert out.max() <= arr.max() + 1e-9


@SETTINGS
@given(st.lists(st.floats(-1000.0, 5000.0), min_size=2, max_size=3000), st.floats(0.5, 50.0),
       st.floats(0.0, 1000.0))
def test_moving_average_is_scipys_uniform_filter(values: list[float], step: float,
                                                 window: float) -> None:
    """The running-sum average against SciPy's (the implementation it replaced)."""
    from scipy.ndimage import uniform_filter1d

    arr = np.asarray(values)
    size = window_samples(window, step)
    want = uniform_filter1d(arr, size=size, mode="nearest") if size > 1 else arr
    np.testing.assert_allclose(moving_average(arr, step, window), want, rtol=0, atol=1e-8)


@SETTINGS
@given(st.floats(-100.0, 3000.0), st.integers(2, 200), st.floats(0.0, 500.0))
def test_moving_average_keeps_constant(level: float, n: int, window: float) -> None:
    out = moving_average(np.full(n, level), 10.0, window)
    np.testing.assert_allclose(out, level, rtol=1e-12, atol=1e-9)


@SETTINGS
@given(profiles(min_points=1, max_points=80))
def test_hampel_keeps_length(profile: tuple) -> None:
    distance, elevation = profile
    out, n = hampel_despike(distance, elevation)
    assert out.shape == elevation.shape
    assert np.all(np.isfinite(out))
    assert 0 <= n <= elevation.size
    assert np.count_nonzero(out != elevation) == n


@SETTINGS
@given(st.floats(1.0, 30.0), st.integers(2, 300), st.floats(-0.6, 0.6), st.floats(-100, 3000))
def test_hampel_keeps_uniform_ramps(step: float, n: int, grade: float, start: float) -> None:
    distance = step * np.arange(n)
    ramp = start + grade * distance
    same, replaced = hampel_despike(distance, ramp)
    assert replaced == 0
    np.testing.assert_array_equal(same, ramp)


@SETTINGS
@given(profiles(), st.floats(1.0, 100.0), st.floats(0.0, 300.0))
def test_from_profile_invariants(profile: tuple, step: float, window: float) -> None:
    distance, elevation = profile
    raw = Route.from_profile(distance, elevation, step_m=step)
    smooth = Route.from_profile(distance, elevation, step_m=step, smoothing_window_m=window)
    length = float(distance[-1] - distance[0])
    for r in (raw, smooth):
        assert r.distance_m[0] == 0.0
        assert r.total_distance_m == pytest.approx(length, rel=1e-12)
        assert np.all(np.diff(r.distance_m) > 0.0)
        assert np.all(np.isfinite(r.elevation_m))
        assert np.all((r.heading_rad >= 0.0) & (r.heading_rad < 2 * np.pi))
        assert r.step_m <= step * (1 + 1e-9)
    assert smooth.n_nodes == raw.n_nodes
    assert smooth.climbing_m <= raw.climbing_m + 1e-6
    assert raw.climbing_m <= positive_rise(elevation) + 1e-6


@SETTINGS
@given(profiles(min_points=2, max_points=30), st.floats(1.0, 100.0), st.floats(1.0, 300.0))
def test_resample_route(profile: tuple, step: float, new_step: float) -> None:
    distance, elevation = profile
    r = Route.from_profile(distance, elevation, step_m=step)
    s = r.resample(new_step)
    assert s.total_distance_m == r.total_distance_m
    assert np.all(np.diff(s.distance_m) > 0.0)
    assert s.climbing_m <= r.climbing_m + 1e-6
    assert s.name == r.name and s.notes == r.notes
    grades = r.segment_grades(s.distance_m)
    assert grades.size == s.n_nodes - 1
    np.testing.assert_allclose(grades, np.diff(s.elevation_m) / np.diff(s.distance_m),
                               rtol=1e-9, atol=1e-9)
