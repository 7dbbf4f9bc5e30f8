"""The backward kernel over padded SOC rows (dp/kernel.backward_stage: inf below an empty
battery, the full battery's value above a full one) against the kernel that cuts each
control's SOC range to the grid and takes a charge past full at full
(dp/kernel.reference_stage): the same values up to float32 rounding, the same infeasible
states; and the padding is what makes it so (a pad that is not inf changes the values)."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp import DPSettings, StateGrid
from ebike_ocp.dp.backward_pass import StageSolver, padded_rows
from ebike_ocp.dp.kernel import (
    LANES,
    backward_stage,
    backward_stage_one_thread,
    reference_stage,
)
from ebike_ocp.mesh import MeshInputs


def _mesh(n: int = 12, dx: float = 50.0) -> MeshInputs:
    grades = 0.09 * np.sin(np.arange(n) * 0.9)  # climbs and descents: both SOC shift signs
    nodes = np.arange(n + 1) * dx
    elev = np.concatenate([[0.0], np.cumsum(grades * dx)])
    return MeshInputs(nodes, elev, grades, np.zeros(n))


def _padded_stage(v_next: np.ndarray, args: tuple[np.ndarray, ...],
                  pad_value: float = np.inf) -> np.ndarray:
    S, Sf = args[3], args[6]
    vp, pad, n_out = padded_rows(v_next, S, Sf)
    if pad_value != np.inf:
        vp[~np.isfinite(vp)] = pad_value
    wide = np.empty((*v_next.shape[:2], n_out), dtype=np.float32)
    backward_stage(vp, pad, *args, wide)
    return wide[:, :, :v_next.shape[2]]


@pytest.mark.parametrize("dsoc", [0.012, 0.024, 0.05])  # 85, 43, 21 SOC cells
def test_padded_kernel_gives_the_cut_kernels_values(params, dsoc):
    settings = DPSettings(dsoc=dsoc, dx_m=50.0)
    grid = StateGrid.build(settings, params)
    mesh = _mesh()
    solver = StageSolver(mesh, grid, settings, params)
    v_next = solver.terminal()
    v_next[:, :, : len(grid.soc) // 5] = np.inf  # an infeasible low battery, as after a bound
    for i in range(mesh.n_intervals - 1, -1, -1):
        args = solver.kernel_inputs(i)
        want = np.empty_like(v_next)
        reference_stage(v_next, *args, want)
        got = _padded_stage(v_next, args)
        assert np.array_equal(np.isfinite(got), np.isfinite(want))
        fin = np.isfinite(want)
        # float32 rounding of the same interpolation, compiled in another loop order
        assert np.all(np.abs(got[fin] - want[fin]) <= 4 * np.spacing(want[fin]))
        v_next = want
    assert np.isfinite(v_next).any() and not np.isfinite(v_next).all()


def test_the_one_thread_kernel_gives_the_parallel_kernels_bits(params):
    """On one thread (2 cores) the kernel runs compiled without parallel loops: the same
    operations in the same order, so the same float32 bits as the parallel kernel on all
    its threads, stage after stage (and the same infeasible states)."""
    import numba

    settings = DPSettings(dsoc=0.024, dx_m=50.0)
    grid = StateGrid.build(settings, params)
    mesh = _mesh()
    solver = StageSolver(mesh, grid, settings, params)
    v_next = solver.terminal()
    v_next[:, :, : len(grid.soc) // 5] = np.inf  # an infeasible low battery, as after a bound
    threads = numba.get_num_threads()
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    try:
        for i in range(mesh.n_intervals - 1, -1, -1):
            args = solver.kernel_inputs(i)
            vp, pad, n_out = padded_rows(v_next, args[3], args[6])
            one, par = (np.empty((*v_next.shape[:2], n_out), dtype=np.float32)
                        for _ in range(2))
            backward_stage_one_thread(vp, pad, *args, one)
            backward_stage(vp, pad, *args, par)
            assert np.array_equal(one[:, :, :v_next.shape[2]].view(np.uint32),
                                  par[:, :, :v_next.shape[2]].view(np.uint32))
            v_next = np.ascontiguousarray(par[:, :, :v_next.shape[2]])
    finally:
        numba.set_num_threads(threads)
    assert np.isfinite(v_next).any() and not np.isfinite(v_next).all()


def test_a_finite_pad_would_change_the_values(params):
    """The kernel relaxes whole padded rows; only the inf pad keeps a control whose SOC
    leaves the grid out (a pad of 0 s would make it a shortcut)."""
    settings = DPSettings(dsoc=0.024, dx_m=50.0)
    grid = StateGrid.build(settings, params)
    solver = StageSolver(_mesh(), grid, settings, params)
    v_next = np.full(grid.shape, 100.0, dtype=np.float32)
    args = solver.kernel_inputs(3)
    want = np.empty_like(v_next)
    reference_stage(v_next, *args, want)
    ok = _padded_stage(v_next, args)
    assert np.all(np.abs(ok - want) <= 4 * np.spacing(want))
    bad = _padded_stage(v_next, args, pad_value=0.0)
    assert (bad < want - 1.0).any()  # the edges of the SOC grid reach into the pad


def test_rows_are_padded_to_whole_vectors():
    v = np.zeros((3, 2, 85), np.float32)
    v[:, :, -1] = np.arange(6, dtype=np.float32).reshape(3, 2)  # the full battery's values
    S = np.array([[[-2.5, 1.2]]])
    vp, pad, n_out = padded_rows(v, S, np.full((1, 1, 1), np.inf))
    assert n_out % LANES == 0 and n_out >= 85
    assert pad >= 3 and vp.shape[2] >= pad + n_out + 1 + 2
    assert np.array_equal(vp[:, :, pad:pad + 85], v)
    # below an empty battery inf (no charge to draw); above a full one its value (a charge
    # past full stops at full)
    assert np.all(np.isinf(vp[:, :, :pad]))
    assert np.array_equal(vp[:, :, pad + 85:], np.broadcast_to(v[:, :, -1:],
                                                               vp[:, :, pad + 85:].shape))


def test_a_charge_past_full_takes_the_full_batterys_value(params):
    """A stage that only regenerates (a descent) from every SOC: the cells whose charge
    would pass full take the full battery's value in both kernels (they were cut, infeasible,
    before), and nothing lands below empty."""
    settings = DPSettings(dsoc=0.05, dx_m=50.0)
    grid = StateGrid.build(settings, params)
    solver = StageSolver(_mesh(), grid, settings, params)
    v_next = np.full(grid.shape, 100.0, dtype=np.float32)
    v_next[:, :, -1] = 50.0  # full is worth 50 s less
    args = solver.kernel_inputs(3)
    S = np.array(args[3])
    S[S < 1e30] = 2.5  # every control charges by 2.5 cells
    Sf = np.full_like(np.array(args[6]), np.inf)
    coast = np.zeros_like(np.array(args[7]))
    args = (*args[:3], S, args[4], args[5], Sf, coast)
    want = np.empty_like(v_next)
    reference_stage(v_next, *args, want)
    got = _padded_stage(v_next, args)
    fin = np.isfinite(want)
    assert np.array_equal(np.isfinite(got), fin)
    assert np.all(np.abs(got[fin] - want[fin]) <= 4 * np.spacing(want[fin]))
    assert fin.any() and all(np.array_equal(fin[:, :, j], fin[:, :, 0]) for j in (-3, -2, -1))
    # SOC cells n-3, n-2, n-1 charge past full: the full battery's value plus the stage time
    assert np.all((want[:, :, -3:][fin[:, :, -3:]] - 50.0) < np.max(np.array(args[0])) + 1e-3)
    # (cell n-4 lands half way between n-2 and full; the cells below it short of full)
    assert np.all(want[:, :, :-4][fin[:, :, :-4]] > 100.0)


def test_compiled_sof_cells_are_the_numpy_cells_bit_for_bit(params):
    """The stage tables' SOF cells (compiled, one pass) against table._cells with the masks:
    the same indices and weights, grid points snapped, the top point, NaN, inf and values off
    the grid, on a real stage's SOF1 values and on made-up ones."""
    from ebike_ocp.dp.backward_pass import _sof_cells, stage_tables
    from ebike_ocp.dp.table import _cells
    from ebike_ocp.model.drivetrain import CADENCE_MODELS

    grid = StateGrid.build(DPSettings(), params)
    sof = grid.sof
    h = sof[1] - sof[0]
    made = np.concatenate([
        np.linspace(-0.2, 1.2, 2001), sof, sof + 1e-12, sof - 1e-12, sof + 0.5 * h,
        [np.nan, np.inf, -np.inf, 1.0, 1.0 + 1e-12, 1.0 - 1e-12, 0.0, -1e-12],
    ])
    rng = np.random.default_rng(1)
    for x in [made, rng.uniform(-0.1, 1.1, (31, 31, 25))]:
        ok = rng.random(x.shape) < 0.8
        with np.errstate(invalid="ignore"):  # NaN and inf among the inputs
            j, a, valid = _cells(x, sof)
        want_j = np.where(ok & valid, j, -1).astype(np.int32)
        want_a = np.where(want_j >= 0, a, 0.0).astype(np.float32)
        got_j, got_a = _sof_cells(x, ok, grid)
        assert np.array_equal(got_j, want_j) and np.array_equal(got_a, want_a)
    tab = stage_tables(grid, DPSettings(), 50.0, CADENCE_MODELS["smooth"], params)
    assert (tab.J >= 0).any() and (tab.J < 0).any()


@pytest.mark.parametrize("rider", ["paper", "trained-amateur"])
def test_a_solve_with_the_reference_kernel_rides_the_same(hilly, rider, monkeypatch):
    """The whole DP (both passes of the CP rider's time reference, the forward pass) with
    the kernel before (reference_stage, SOC ranges cut to the grid, no pad) and with the
    padded kernel: the value at the start and the travel time agree to float32 rounding."""
    from ebike_ocp.dp import backward_pass, solve_route_dp
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import load_rider

    p = load_rider(rider).apply(Params())
    settings = DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.024, dx_m=50.0)
    padded = solve_route_dp(hilly, p, settings).plan.summary

    def unpadded(vp, pad, dt, J, A, S, Jf, Af, Sf, coast, wide):
        v_next = vp[:, :, pad:pad + grid_soc]
        out = np.empty(v_next.shape, dtype=np.float32)
        reference_stage(np.ascontiguousarray(v_next), dt, J, A, S, Jf, Af, Sf, coast, out)
        wide[:, :, :grid_soc] = out

    grid_soc = len(StateGrid.build(settings, p).soc)
    monkeypatch.setattr(backward_pass, "backward_stage", unpadded)
    monkeypatch.setattr(backward_pass, "backward_stage_one_thread", unpadded)
    before = solve_route_dp(hilly, p, settings).plan.summary
    assert padded["dp_value_s"] == pytest.approx(before["dp_value_s"], abs=0.01)
    assert padded["travel_time_s"] == pytest.approx(before["travel_time_s"], abs=0.05)
