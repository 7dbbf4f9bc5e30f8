"""The MPC's re-plan budget is counted in IPOPT iterations: a scenario and seed give the same
ride whatever else the machine is doing."""

from __future__ import annotations

import multiprocessing as mp
import os

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.mpc import SCENARIOS, MpcConfig, MpcStrategy
from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings
from ebike_ocp.studies.closed_loop import ride


# (the ignore below: multiprocessing.synchronize is imported by mp at run time, not in its stub)
def _burn(stop: mp.synchronize.Event) -> None:  # type: ignore[name-defined]
    x = 0
    while not stop.is_set():
        x = (x * 1103515245 + 12345) % 2**31


def _ride(route: Route) -> tuple[float, list[tuple[int, bool]]]:
    # a budget tight enough that some re-plans run out of it: exactly where a wall-clock
    # budget made the ride depend on the load
    cfg = MpcConfig(dx_m=250.0, replan_every_m=1000.0, max_iter=4)
    mpc = MpcStrategy(route, Params(), cfg)
    r = ride(route, Params(), SCENARIOS["gusty"], mpc, SimSettings(dt_s=1.0))
    assert r.finished
    return r.travel_time_s, [(rec.iterations, rec.fallback) for rec in mpc.records]


def test_mpc_ride_does_not_depend_on_machine_load() -> None:
    x = np.linspace(0.0, 6000.0, 121)
    route = Route.from_profile(x, 40.0 * np.sin(x / 900.0) + 0.02 * x, name="synthetic-6km")
    quiet_time, quiet_records = _ride(route)
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    burners = [ctx.Process(target=_burn, args=(stop,), daemon=True)
               for _ in range(max(2, os.cpu_count() or 2))]
    for b in burners:
        b.start()
    try:
        busy_time, busy_records = _ride(route)
    finally:
        stop.set()
        for b in burners:
            b.join(timeout=10)
    assert round(busy_time) == round(quiet_time)  # to the second, and in fact exactly:
    assert busy_time == quiet_time
    assert busy_records == quiet_records
    assert any(fb for _, fb in quiet_records), "the budget should have stopped some re-plans"


@pytest.mark.parametrize("bad", [0, -3, 2.5])
def test_budget_must_be_a_positive_whole_number_of_iterations(bad: object) -> None:
    with pytest.raises(InputError, match=r"mpc\.max_iter"):
        # (the ignore below: a wrong type on purpose: the config must refuse it)
        MpcConfig(max_iter=bad)  # type: ignore[arg-type]
