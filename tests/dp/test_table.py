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


def test_compiled_trilinear_is_the_numpy_loop_bit_for_bit():
    """interpolate's compiled path for a float32 value function on three grids gives what
    its numpy corner loop gives: the same bits, inf out of the grid and next to an infinite
    corner with positive weight, the top of each grid included."""
    from ebike_ocp.dp.table import _interpolate_loop, _trilinear, interpolate

    rng = np.random.default_rng(3)
    grids = [np.linspace(1.0, 14.0, 31), np.linspace(0.0, 1.0, 25), np.linspace(0.0, 1.0, 85)]
    values = (1000.0 + 300.0 * rng.random((31, 25, 85))).astype(np.float32)
    values[3, 4, :10] = np.inf
    pts = [rng.uniform(g[0] - 0.3, g[-1] + 0.3, (121, 16)) for g in grids]
    for p, g in zip(pts, grids, strict=True):
        p[:3, :3] = g[-1]  # the top end (weight 0 on a clamped corner)
        p[3:6, :2] = g[1]  # on a grid point
    pts[0][7, 0], pts[1][7, 0], pts[2][7, 0] = grids[0][3] + 0.1, grids[1][4], grids[2][5]
    pts[1][8, 0], pts[2][8, 1] = np.nan, np.inf  # a failed transition: inf
    axes = list(zip(pts, grids, strict=True))
    want = _interpolate_loop(values, axes)
    got = _trilinear(values, axes)
    assert np.array_equal(got, want)
    assert np.isinf(want).any() and np.isfinite(want).any() and np.isinf(want[7, 0])
    assert np.isinf(want[8, 0]) and np.isinf(want[8, 1])
    assert np.array_equal(interpolate(values, axes), want)  # the path interpolate takes
    # float64 values and index axes keep the numpy loop
    assert np.array_equal(interpolate(values.astype(float), axes), want)
    j = np.zeros((121, 16), dtype=np.int64)
    idx_axes = [(j, None), (pts[1], grids[1]), (pts[2], grids[2])]
    assert np.array_equal(interpolate(values, idx_axes), _interpolate_loop(values, idx_axes))
