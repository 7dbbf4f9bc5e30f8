"""Shared fixtures of the DP tests: small routes and a solved climb, computed once."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.params import Params
from ebike_ocp.routes import Route, load_route


@pytest.fixture(scope="session")
def params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def hilly() -> Route:
    """3 km: a 6 % climb, a descent, a flat (a few dozen 125 m segments)."""
    x = np.array([0.0, 1000.0, 2000.0, 3000.0])
    z = np.array([0.0, 60.0, 20.0, 20.0])
    return Route.from_profile(x, z, name="hilly-3k")


@pytest.fixture(scope="session")
def climb() -> Route:
    return load_route("mt-tam-climb")


@pytest.fixture(scope="session")
def climb_dp(climb: Route, params: Params):
    return solve_route_dp(climb, params, DPSettings())


@pytest.fixture(scope="session")
def hilly_dp(hilly: Route, params: Params):
    return solve_route_dp(hilly, params, DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048))
