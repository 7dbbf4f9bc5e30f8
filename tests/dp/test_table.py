"""The feedback table: save / load round trip, the feedback law, the memory refusal."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp import DPSettings, DPTable, memory_estimate_mb, solve_route_dp
from ebike_ocp.dp.grid import StateGrid
from ebike_ocp.errors import InputError


def test_save_load_round_trip(hilly_dp, tmp_path):
    table = hilly_dp.table
    path = table.save(tmp_path / "t.npz")
    back = DPTable.load(path)
    assert back.value_s.dtype == np.float32
    assert np.array_equal(back.value_s, table.value_s)
    for name in ("v", "sof", "soc", "p_rider"):
        assert np.array_equal(getattr(back.grid, name), getattr(table.grid, name))
    assert np.array_equal(back.nodes_m, table.nodes_m)
    assert back.params == table.params and back.settings == table.settings
    a, b = table(1234.0, 6.1, 0.31, 0.77), back(1234.0, 6.1, 0.31, 0.77)
    assert a == b


def test_load_rejects_other_files(tmp_path):
    with pytest.raises(InputError):
        DPTable.load(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(3))
    with pytest.raises(InputError):
        DPTable.load(bad)


def test_feedback_law(hilly_dp, params):
    table = hilly_dp.table
    d = table(0.0, params.initial.v_mps, 0.0, 1.0)
    assert d is not None and d.segment == 0
    assert 0.0 <= d.p_rider_w <= params.rider.p_max_w
    assert -params.motor.p_regen_max_w <= d.p_em_w <= params.motor.p_motoring_max_w
    assert d.expected_time_to_go_s == pytest.approx(hilly_dp.plan.travel_time_s, rel=0.05)
    # mid-segment and off-grid: still a decision for the rest of the segment
    mid = table(1060.0, 4.37, 0.52, 0.41)
    assert mid is not None and mid.segment == int(1060.0 // table.nodes_m[1])


def test_memory_refusal(hilly, params):
    with pytest.raises(InputError, match=r"MB"):
        solve_route_dp(hilly, params, DPSettings(max_memory_mb=1.0))


def test_memory_estimate_grows_with_the_grid(params):
    a = memory_estimate_mb(StateGrid.build(DPSettings(), params), 1214)
    b = memory_estimate_mb(StateGrid.build(DPSettings(dsoc=0.006), params), 1214)
    assert b > a > 150.0
    # the century on the default grid (the paper's but dSOC 0.012) is within the 1 GB
    assert a < 1024.0


@pytest.mark.parametrize("kw", [{"dv_mps": 0.0}, {"dsof": float("nan")}, {"drivetrain": "x"},
                                {"dsoc": 2.0}, {"soc_final_min": 1.5}])
def test_bad_settings(kw):
    with pytest.raises(InputError):
        DPSettings(**kw)
