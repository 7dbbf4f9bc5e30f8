"""A simulated ride's intensity figures come from its own time steps: one ride, one work figure.

Before, summary.json took NP, IF, TSS, VI and ``rider_work_kj`` from the 50 m rows (each the
rider power at the instant its node was passed, held over the row) while ``rider_work_wh`` is
the simulator's step account: on mt-tam-climb the plan ridden said 122.87 Wh and 449.13 kJ
(124.76 Wh, +1.5 %), aggressive +0.7 %, the MPC -0.7 %."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ebike_ocp.metrics.intensity import NP_WINDOW_S, intensity
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.report.plan_files import write_plan_outputs
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings, simulate
from ebike_ocp.sim.strategies import AggressiveStrategy


def _np_on_a_one_second_grid(log) -> float:
    """NP from the step log alone, not through ebike_ocp.metrics: the power held over each
    step sampled every millisecond, each whole second's samples averaged, the 30-s trailing
    mean, its 4th-power mean, the 4th root."""
    start = log["time_s"].to_numpy(float)
    end = start + log["dt_s"].to_numpy(float)
    power = log["p_rider_w"].to_numpy(float)
    n = int(np.floor(end[-1] - start[0]))
    ms = start[0] + (np.arange(n * 1000) + 0.5) / 1000.0  # the midpoints of the milliseconds
    held = power[np.searchsorted(end, ms, side="right")]
    per_second = held.reshape(n, 1000).mean(axis=1)
    rolling = np.convolve(per_second, np.ones(NP_WINDOW_S) / NP_WINDOW_S, mode="valid")
    return float(np.mean(rolling ** 4) ** 0.25)


@pytest.fixture(scope="module")
def ride(short_climb: Route, tmp_path_factory: pytest.TempPathFactory):
    """The aggressive strategy (full assist while it lasts: a rider power that varies) over the
    first 5 km of the climb, written as `simulate` writes it; its result and summary.json."""
    p = load_rider("trained-amateur").apply(Params())
    res = simulate(short_climb, p, AggressiveStrategy(), SimSettings())
    res.plan.summary["rider"] = {"ftp_w": 260.0}
    out = tmp_path_factory.mktemp("ride")
    write_plan_outputs(res.plan, out, figure=False)
    return res, json.loads((out / "summary.json").read_text())


def test_the_work_in_kj_is_the_step_accounts(ride) -> None:
    res, s = ride
    assert s["rider_work_kj"] == pytest.approx(s["rider_work_wh"] * 3.6, rel=1e-3)
    assert s["intensity"]["record"] == "the method's own time steps"
    # (the rows, the summary's former source, miss the account on this ride: 117.8 kJ
    # against 122.9 kJ, NP 336.9 W against 348.6 W)
    rows = intensity(res.plan.column("time_s"), res.plan.column("p_rider_w"), None)
    assert abs(rows["work_kj"] / (s["rider_work_wh"] * 3.6) - 1.0) > 0.01
    assert abs(rows["np_w"] / s["np_w"] - 1.0) > 0.01


def test_np_is_the_step_logs_on_a_one_second_grid(ride) -> None:
    res, s = ride
    np_w = _np_on_a_one_second_grid(res.log)  # (the milliseconds' sampling: 1e-5 off)
    assert s["np_w"] == pytest.approx(np_w, rel=1e-4)
    assert s["intensity_factor"] == pytest.approx(np_w / 260.0, rel=1e-4)
    duration = res.plan.summary["travel_time_s"]
    assert s["tss"] == pytest.approx(100.0 * duration / 3600.0 * (np_w / 260.0) ** 2, rel=2e-4)
    assert s["variability_index"] == pytest.approx(
        np_w / (s["rider_work_wh"] * 3600.0 / duration), rel=1e-3)
