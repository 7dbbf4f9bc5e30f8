"""Fixtures shared by the whole suite."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

from ebike_ocp.params import Params
from ebike_ocp.routes import Route, load_route

# Property tests explore the same examples on every run, so CI is reproducible; set
# HYPOTHESIS_PROFILE=explore to search fresh random examples locally.
settings.register_profile("default", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

REPO = Path(__file__).resolve().parents[1]
SHARED_ROUTES = REPO.parent / "shared" / "routes"


@pytest.fixture(scope="session")
def paper_params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def climb_route() -> Route:
    """The bundled 20 km Mt. Tam climb: short enough for fast tests, real GPS data."""
    return load_route("mt-tam-climb")
