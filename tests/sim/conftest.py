"""Fixtures of the simulator tests: small synthetic routes."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.routes import Route


def flat_route(length_m: float = 5000.0) -> Route:
    return Route.from_profile([0.0, length_m], [100.0, 100.0], name="flat", step_m=10.0)


def hill_route(length_m: float = 6000.0, rise_m: float = 150.0) -> Route:
    """Up at a steady grade over the middle third, flat around it."""
    x = np.array([0.0, length_m / 3, 2 * length_m / 3, length_m])
    z = np.array([0.0, 0.0, rise_m, rise_m])
    return Route.from_profile(x, z, name="hill", step_m=10.0)


@pytest.fixture
def flat() -> Route:
    return flat_route()


@pytest.fixture
def hill() -> Route:
    return hill_route()
