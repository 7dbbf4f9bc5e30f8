"""Haversine distances and bearings against hand-checked values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ebike_ocp.routes.geo import EARTH_RADIUS_M, haversine_m, initial_bearing_rad


def test_one_degree_of_latitude() -> None:
    # R * π / 180 = 6371008.8 * 0.0174532925 = 111195.08 m
    assert haversine_m(0.0, 0.0, 1.0, 0.0) == pytest.approx(111195.08, abs=0.01)


def test_one_degree_of_longitude_at_60_north() -> None:
    # along the parallel the chord is slightly shorter than R cos(60°) π/180 = 55597.5 m
    d = float(haversine_m(60.0, 0.0, 60.0, 1.0))
    assert d == pytest.approx(55597.0, abs=1.0)
    assert d < EARTH_RADIUS_M * math.cos(math.radians(60.0)) * math.pi / 180.0


def test_quarter_meridian_and_antipode() -> None:
    assert haversine_m(0.0, 0.0, 90.0, 0.0) == pytest.approx(EARTH_RADIUS_M * math.pi / 2)
    assert haversine_m(0.0, 0.0, 0.0, 180.0) == pytest.approx(EARTH_RADIUS_M * math.pi)


def test_known_city_pair() -> None:
    # Paris (48.8566 N, 2.3522 E) to London (51.5074 N, 0.1278 W): about 343.9 km on a sphere
    assert haversine_m(48.8566, 2.3522, 51.5074, -0.1278) == pytest.approx(343_900, rel=2e-3)


def test_zero_distance_and_vectorised() -> None:
    d = haversine_m(np.array([10.0, 10.0]), np.array([20.0, 20.0]), np.array([10.0, 10.001]),
                    np.array([20.0, 20.0]))
    assert d[0] == 0.0
    assert d[1] == pytest.approx(111.195, abs=1e-3)


@pytest.mark.parametrize(
    ("lat2", "lon2", "expected_deg"),
    [(1.0, 0.0, 0.0), (0.0, 1.0, 90.0), (-1.0, 0.0, 180.0), (0.0, -1.0, 270.0)],
)
def test_bearings(lat2: float, lon2: float, expected_deg: float) -> None:
    b = float(initial_bearing_rad(0.0, 0.0, lat2, lon2))
    assert math.degrees(b) == pytest.approx(expected_deg, abs=1e-9)
