"""The bundled routes are found and load."""

from __future__ import annotations

import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.routes import BUNDLED_ROUTES, DEFAULT_ROUTE, bundled_route_path, load_route


def test_names() -> None:
    assert DEFAULT_ROUTE == "mt-tam-century"
    assert BUNDLED_ROUTES[DEFAULT_ROUTE] == "mt_tam_century_2014.gpx"
    for name in BUNDLED_ROUTES:
        assert bundled_route_path(name).is_file()


def test_unknown_name_lists_known() -> None:
    with pytest.raises(InputError, match="mt-tam-century") as info:
        bundled_route_path("nowhere")
    assert "mt-tam-climb" in str(info.value)


def test_short_climb() -> None:
    r = load_route("mt-tam-climb")
    assert r.name == "mt-tam-climb"
    assert 15_000 < r.total_distance_m < 25_000
    assert 600 < r.climbing_m < 1000
    assert 0.08 < r.max_grade() < 0.15
    assert r.source.endswith("mt_tam_climb.csv")
    assert r.heading_rad.std() > 0.1  # the table carries positions, so heading is known


def test_century_loads_by_name() -> None:
    r = load_route("mt-tam-century")
    assert r.total_distance_m == pytest.approx(151_750, rel=0.01)
    assert r.climbing_m == pytest.approx(2975, rel=0.05)
