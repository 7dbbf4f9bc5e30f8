"""Fixtures of the NLP tests: the refined plan of the climb at dx 125 m, solved once."""

from __future__ import annotations

import pytest

from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.routes import Route


@pytest.fixture(scope="session")
def climb_result(climb_route: Route, paper_params: Params):
    """The paper's bicycle on the bundled climb at dx 125 m, refined, with its secondary solve:
    the plan that test_solve, test_along_road, test_checkers_reject_forgeries and
    test_budget_refined all audit (one solve, about 15 s, instead of one per module). Tests
    must not change it: they copy its table before forging a row."""
    return solve_route(climb_route, paper_params,
                       OcpSettings(dx_m=125.0, measure_secondary_cost=True))
