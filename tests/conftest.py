"""Fixtures shared by the whole suite."""

from __future__ import annotations

from pathlib import Path

import pytest

from ebike_ocp.params import Params
from ebike_ocp.routes import Route, load_route

REPO = Path(__file__).resolve().parents[1]
SHARED_ROUTES = REPO.parent / "shared" / "routes"


@pytest.fixture(scope="session")
def paper_params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def climb_route() -> Route:
    """The bundled 20 km Mt. Tam climb: short enough for fast tests, real GPS data."""
    return load_route("mt-tam-climb")
