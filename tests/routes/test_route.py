"""Route construction, interpolation and statistics on synthetic profiles."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.routes import Route


def ramp(length_m: float = 1000.0, grade: float = 0.05) -> Route:
    d = np.array([0.0, length_m])
    return Route.from_profile(d, grade * d, name="ramp", step_m=10.0)


def test_ramp_statistics() -> None:
    r = ramp()
    assert r.total_distance_m == 1000.0
    assert r.n_nodes == 101
    assert r.step_m == pytest.approx(10.0)
    assert r.climbing_m == pytest.approx(50.0)
    assert r.descent_m == pytest.approx(0.0)
    assert r.max_grade() == pytest.approx(0.05)
    assert r.min_grade() == pytest.approx(0.05)
    np.testing.assert_allclose(r.segment_grades(np.array([0.0, 333.0, 1000.0])), [0.05, 0.05])


def test_summary_is_json_ready() -> None:
    s = ramp().summary()
    json.dumps(s)
    assert set(s) >= {"name", "source", "distance_m", "climbing_m", "descent_m", "max_grade",
                      "min_grade", "elevation_min_m", "elevation_max_m", "n_nodes", "step_m",
                      "notes"}


def test_resample_ends_exactly_at_length() -> None:
    r = ramp(1234.5).resample(100.0)
    assert r.n_nodes == 14  # ceil(12.345) = 13 intervals
    assert r.distance_m[-1] == 1234.5
    np.testing.assert_allclose(np.diff(r.distance_m), 1234.5 / 13)


def test_heading_interpolates_through_north() -> None:
    d = np.array([0.0, 100.0])
    r = Route.from_profile(d, np.zeros(2), heading_rad=np.radians([350.0, 10.0]), step_m=50.0)
    mid = float(r.heading_at(np.array([50.0]))[0])
    assert min(mid, 2 * math.pi - mid) == pytest.approx(0.0, abs=1e-9)
    seg = float(r.segment_headings(np.array([0.0, 100.0]))[0])
    assert min(seg, 2 * math.pi - seg) == pytest.approx(0.0, abs=1e-9)


def test_segment_headings_exact_mean() -> None:
    # heading vector turning linearly from east to north: the mean over the whole is north-east
    d = np.array([0.0, 1000.0])
    r = Route.from_profile(d, np.zeros(2), heading_rad=np.radians([90.0, 0.0]), step_m=100.0)
    assert math.degrees(r.segment_headings(np.array([0.0, 1000.0]))[0]) == pytest.approx(45.0)
    assert len(r.segment_headings(np.array([0.0, 250.0, 600.0, 1000.0]))) == 3


def test_arrays_are_read_only() -> None:
    r = ramp()
    with pytest.raises(ValueError):
        r.elevation_m[0] = 1.0


@pytest.mark.parametrize(
    ("distance", "elevation", "match"),
    [
        ([0.0], [1.0], "at least two"),
        ([0.0, 1.0, float("nan")], [0.0, 1.0, 2.0], "NaN"),
        ([0.0, 1.0], [0.0, float("nan")], "NaN"),
        ([0.0, 2.0, 2.0], [0.0, 1.0, 2.0], "strictly increasing"),
        ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], "strictly increasing"),
        ([0.0, 1.0], [0.0, 1.0, 2.0], "elevations"),
    ],
)
def test_from_profile_refuses(distance: list[float], elevation: list[float], match: str) -> None:
    with pytest.raises(InputError, match=match):
        Route.from_profile(np.array(distance), np.array(elevation))


def test_route_validates_grid() -> None:
    with pytest.raises(InputError, match="uniformly"):
        Route("x", np.array([0.0, 1.0, 3.0]), np.zeros(3), np.zeros(3), "test")
    with pytest.raises(InputError, match="start at 0"):
        Route("x", np.array([1.0, 2.0]), np.zeros(2), np.zeros(2), "test")


def test_short_route_max_grade_uses_whole_length() -> None:
    r = ramp(100.0, 0.1)
    assert r.max_grade(200.0) == pytest.approx(0.1)


def test_smoothing_keeps_length_and_lowers_climbing() -> None:
    d = np.arange(0.0, 2001.0, 5.0)
    e = 20.0 * np.sin(d / 50.0)
    raw = Route.from_profile(d, e, step_m=5.0)
    smooth = Route.from_profile(d, e, step_m=5.0, smoothing_window_m=200.0)
    assert smooth.n_nodes == raw.n_nodes
    assert smooth.climbing_m < raw.climbing_m


def test_positions_are_kept_through_loading_and_resampling(climb_route: Route) -> None:
    assert climb_route.has_positions
    assert climb_route.lat_deg.shape == climb_route.distance_m.shape
    coarse = climb_route.resample(125.0)
    assert coarse.has_positions and coarse.lat_deg.size == coarse.n_nodes
    lat, lon = climb_route.position_at(coarse.distance_m)
    np.testing.assert_allclose(coarse.lat_deg, lat)
    np.testing.assert_allclose(coarse.lon_deg, lon)
    # the first and last nodes are the file's first and last points
    import pandas as pd

    from ebike_ocp.routes.bundled import bundled_route_path

    raw = pd.read_csv(bundled_route_path("mt-tam-climb"), comment="#")
    assert climb_route.lat_deg[0] == pytest.approx(raw["lat"].iloc[0], abs=1e-9)
    assert climb_route.lon_deg[-1] == pytest.approx(raw["lon"].iloc[-1], abs=1e-9)


def test_routes_without_positions_say_so() -> None:
    r = ramp()
    assert not r.has_positions and r.resample(50.0).lat_deg is None
    with pytest.raises(InputError, match="no positions"):
        r.position_at([0.0])


@pytest.mark.parametrize(("lat", "lon", "message"), [
    (np.zeros(2), None, "come together"),
    (np.zeros(3), np.zeros(3), "one latitude and longitude per node"),
    (np.array([0.0, 91.0]), np.zeros(2), "finite, in degrees"),
    (np.array([0.0, np.nan]), np.zeros(2), "finite, in degrees"),
])
def test_bad_positions_are_refused(lat, lon, message) -> None:
    with pytest.raises(InputError, match=message):
        Route("x", np.array([0.0, 1.0]), np.zeros(2), np.zeros(2), "test", lat_deg=lat,
              lon_deg=lon)
