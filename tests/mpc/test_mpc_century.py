"""The issue's behavioural must-show figures on the bundled century (slow: about a minute each).

Re-plan wall times are performance targets and are measured by ``benchmarks/mpc_century.py``,
not asserted here. The re-plan budget is lifted to a generous wall time so that what the test
sees depends on IPOPT's iteration cap alone, not on how loaded the machine is.
"""

from __future__ import annotations

import pytest

from ebike_ocp.mpc import SCENARIOS, MpcConfig, compare_closed_loop
from ebike_ocp.params import Params
from ebike_ocp.routes import load_route

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", ["none", "headwind"])
def test_century_closed_loop_must_show(name: str) -> None:
    comp = compare_closed_loop(
        load_route("mt-tam-century"), Params(), SCENARIOS[name],
        MpcConfig(max_wall_time_s=30.0), dp=False,
    )
    s = comp.mpc.summary
    assert s["status"] == "finished"
    assert s["breaches"]["battery_empty_time_s"] == 0.0
    assert s["breaches"]["rider_overask_steps"] == 0
    mpc_t = comp.rides["mpc"].travel_time_s
    blind_t = comp.rides["open-loop"].travel_time_s
    if name == "none":
        assert abs(mpc_t / blind_t - 1.0) <= 0.005
    else:
        assert mpc_t < blind_t
