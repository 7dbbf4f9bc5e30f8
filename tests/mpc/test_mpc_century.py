"""The issue's behavioural must-show figures on the bundled century (slow: about a minute each).

Re-plan wall times are performance targets and are measured by ``benchmarks/mpc_century.py``,
not asserted here. The re-plan budget is lifted to a generous wall time so that what the test
sees depends on IPOPT's iteration cap alone, not on how loaded the machine is.
"""

from __future__ import annotations

import pytest

from ebike_ocp.mpc import SCENARIOS, MpcConfig
from ebike_ocp.params import Params
from ebike_ocp.routes import load_route
from ebike_ocp.studies.closed_loop import compare_closed_loop

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", ["none", "headwind", "rider-weak"])
def test_century_closed_loop_must_show(name: str) -> None:
    comp = compare_closed_loop(
        load_route("mt-tam-century"), Params(), SCENARIOS[name],
        MpcConfig(max_wall_time_s=30.0), dp=False,
    )
    s = comp.mpc.summary
    b = s["breaches"]
    assert s["status"] == "finished"
    assert b["battery_empty_time_s"] == 0.0
    mpc_t = comp.rides["mpc"].travel_time_s
    blind_t = comp.rides["open-loop"].travel_time_s
    if name == "rider-weak":
        # a rider weaker than the model is found out by the first deliveries clipped at his
        # limit (the reveal may exceed his limit by several %), then planned for: over-asked
        # on a few steps of a four-hour ride, and by more than 1 % only at the reveal
        assert s["rider_factor_estimate"]["MVC"] < 0.9
        assert b["rider_overask_time_s"] < 0.01 * mpc_t
        assert b["rider_overask_over_1pct_steps"] <= 3
        assert b["rider_overask_over_5pct_steps"] <= 2
        assert not comp.rides["open-loop"].finished or mpc_t < blind_t
    else:
        assert b["rider_overask_steps"] == 0
    if name == "none":
        assert abs(mpc_t / blind_t - 1.0) <= 0.005
    else:
        assert mpc_t < blind_t
