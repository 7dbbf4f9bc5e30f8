"""The issue's must-show figures on the bundled century (slow: about a minute each)."""

from __future__ import annotations

import pytest

from ebike_ocp.mpc import SCENARIOS, compare_closed_loop
from ebike_ocp.params import Params
from ebike_ocp.routes import load_route

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", ["none", "headwind"])
def test_century_closed_loop_must_show(name: str) -> None:
    comp = compare_closed_loop(load_route("mt-tam-century"), Params(), SCENARIOS[name], dp=False)
    s = comp.mpc.summary
    assert s["status"] == "finished"
    assert s["closed_loop_wall_time_s"] < 90.0
    assert s["replan_time_median_s"] <= 0.25 * (1.1 if name != "none" else 1.0)
    assert s["replan_time_p95_s"] <= 1.0
    assert s["breaches"]["battery_empty_time_s"] == 0.0
    assert s["breaches"]["rider_overask_steps"] == 0
    mpc_t = comp.rides["mpc"].travel_time_s
    blind_t = comp.rides["open-loop"].travel_time_s
    if name == "none":
        assert abs(mpc_t / blind_t - 1.0) <= 0.005
    else:
        assert mpc_t < blind_t
