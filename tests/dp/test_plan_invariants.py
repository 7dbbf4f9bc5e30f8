"""Issue 22: the plan.csv of every method is a ride (distance strictly increasing, time
increasing, SOC and SOF in range), and the DP's plan holds the speed cap in its own controls
(ridden at 1 m steps on the road without the limiter)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from ebike_ocp.checks.reintegration import along_road_check
from ebike_ocp.cli import main
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.dp.ride import MIN_ROW_M
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route

COARSE = ["--dv", "0.88", "--dsof", "0.084", "--dsoc", "0.048"]
#: every command that writes a plan.csv, with options that keep it short (mpc: slow, its
#: closed loop re-plans a few dozen times)
METHODS = {
    "optimize": ["optimize"],
    "dp": ["dp", *COARSE],
    "simulate": ["simulate"],
    "mpc": ["mpc", "--dx", "250", "--dt", "1.0"],
}


def plan_invariants(t: pd.DataFrame) -> dict[str, int]:
    """Rows breaking each plan.csv invariant (0 everywhere for a valid plan table)."""
    x, time_s = t["distance_m"].to_numpy(float), t["time_s"].to_numpy(float)
    sof, soc = t["sof"].to_numpy(float), t["soc"].to_numpy(float)
    return {
        "distance not increasing": int(np.sum(~(np.diff(x) > 0.0))),
        "time not increasing": int(np.sum(~(np.diff(time_s) > 0.0))),
        "SOF out of [0, 1]": int(np.sum(~((sof >= 0.0) & (sof <= 1.0)))),
        "SOC out of [0, 1]": int(np.sum(~((soc >= 0.0) & (soc <= 1.0)))),
    }


def test_the_invariants_can_fail():
    t = pd.DataFrame({"distance_m": [0.0, 10.0, 10.0], "time_s": [0.0, 1.0, 1.0],
                      "sof": [0.0, 0.5, 1.2], "soc": [1.0, 0.5, -0.1]})
    assert plan_invariants(t) == {
        "distance not increasing": 1, "time not increasing": 1,
        "SOF out of [0, 1]": 1, "SOC out of [0, 1]": 1}


def test_plan_csv_keeps_rows_apart_beyond_100_km(tmp_path, hilly_dp):
    """6 significant digits gave 1 m beyond 100 km: rows 0.4 m apart repeated a distance."""
    t = hilly_dp.plan.table.iloc[:4].copy()
    t["distance_m"] = [150_000.0, 150_000.4, 150_000.8, 150_001.2]
    t["time_s"] = [90_000.0, 90_000.03, 90_000.06, 90_000.09]
    Plan(table=t, summary={}).write(tmp_path)
    back = Plan.read(tmp_path).table
    assert np.all(np.diff(back["distance_m"]) > 0.3)
    assert np.all(np.diff(back["time_s"]) > 0.02)


@pytest.mark.parametrize("method", [pytest.param(m, marks=pytest.mark.slow) if m == "mpc"
                                    else m for m in sorted(METHODS)])
def test_every_methods_plan_csv_is_a_ride(method, short_climb_csv, tmp_path):
    out = tmp_path / method
    assert main([*METHODS[method], str(short_climb_csv), "--out", str(out)]) == 0
    plan = Plan.read(out)  # the plan.csv as written and read back
    bad = plan_invariants(plan.table)
    assert bad == dict.fromkeys(bad, 0), bad
    if method == "dp":  # no sliver rows where the mesh's nodes fall beside the road's edges
        assert np.min(np.diff(plan.table["distance_m"])) >= MIN_ROW_M - 1e-6


def test_dp_plan_holds_the_cap_in_its_own_controls(short_climb: Route, params):
    """The first 5 km of the climb roll at the cap: before the split the plan's controls
    reached 14.46 m/s at 1 m steps (3.3 % over), the limiter braking 0.41 Wh away."""
    res = solve_route_dp(short_climb, params, DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048))
    cap = params.limits.v_max_mps
    assert np.max(res.plan.table["v_mps"]) > cap - 1e-6  # it rides at the cap
    for restart in (True, False):
        chk = along_road_check(res.plan, params, short_climb, step_m=1.0, limiter=False,
                               restart=restart)
        assert chk.max_v_mps <= 1.005 * cap, (restart, chk.max_v_mps)
    # what the limiter still brakes is a remainder under MIN_ROW_M, not the cap's work
    assert res.plan.summary["limiter_brake_energy_wh"] < 0.05
