"""The value function kept at checkpoints (dp/store.py): the same values as a whole backward
pass, a plan unchanged, and the memory it holds."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp import DPSettings, StateGrid, backward, solve_route_dp
from ebike_ocp.dp.backward_pass import StageSolver
from ebike_ocp.dp.grid import value_nodes_kept
from ebike_ocp.dp.store import ValueStore, checkpoint_spacing
from ebike_ocp.mesh import MeshInputs

COARSE = DPSettings(dv_mps=0.88, dsof=0.084, dsoc=0.048, dx_m=125.0)


def _mesh(n: int = 23, dx: float = 125.0) -> MeshInputs:
    grades = 0.06 * np.sin(np.arange(n) * 0.7)
    nodes = np.arange(n + 1) * dx
    elev = np.concatenate([[0.0], np.cumsum(grades * dx)])
    return MeshInputs(nodes, elev, grades, np.zeros(n))


@pytest.mark.parametrize("every", [1, 4, 5, 23])
def test_checkpoints_give_the_whole_passes_values(params, every):
    mesh = _mesh()
    grid = StateGrid.build(COARSE, params)
    whole = backward(mesh, grid, COARSE, params)
    store = ValueStore(StageSolver(mesh, grid, COARSE, params), every).run(lambda *a: None)
    # read in the forward pass's order, then backwards (a block recomputed again)
    for node in [*range(mesh.n_intervals + 1), *range(mesh.n_intervals, -1, -1)]:
        assert np.array_equal(store[node], whole[node])
    assert np.array_equal(np.asarray(store), whole)
    if every > 1:
        assert store.recomputed_stages > 0
    if 1 < every < mesh.n_intervals // 2:
        assert store.nbytes < whole.nbytes
    with pytest.raises(IndexError):
        store[mesh.n_intervals + 1]


def test_a_plan_is_the_same_with_its_value_function_at_checkpoints(hilly, params):
    whole = solve_route_dp(hilly, params, COARSE)
    kept = solve_route_dp(hilly, params, DPSettings(**{**COARSE.to_dict(), "keep_value_mb": 0}))
    assert kept.table.value_s.every == checkpoint_spacing(kept.mesh.n_intervals) > 1
    assert whole.table.value_s.every == 1
    assert np.array_equal(whole.plan.table.to_numpy(), kept.plan.table.to_numpy())


def test_nodes_held_grow_as_the_square_root():
    assert value_nodes_kept(3035, 1e9, 65875) == 3036
    held = value_nodes_kept(3035, 96.0, 65875)
    assert held <= 2 * np.sqrt(3035) + 3
    assert held * 65875 * 4 / 2**20 < 30.0  # MB, against 800 MB whole


def test_the_default_keeps_the_whole_value_function_where_memory_allows(monkeypatch):
    from ebike_ocp.dp import grid

    monkeypatch.setattr(grid, "available_memory_mb", lambda: 8000.0)
    assert grid.keep_value_limit_mb(None) == 2000.0  # a quarter of what is available
    monkeypatch.setattr(grid, "available_memory_mb", lambda: 1e6)
    assert grid.keep_value_limit_mb(None) == grid.KEEP_VALUE_CAP_MB
    assert grid.keep_value_limit_mb(96.0) == 96.0  # a limit set is the limit
    # the century at the default grid (800 MB) is kept whole with 8 GB available
    monkeypatch.setattr(grid, "available_memory_mb", lambda: 8000.0)
    assert grid.value_nodes_kept(3035, grid.keep_value_limit_mb(None), 65875) == 3036


@pytest.mark.parametrize("every", [1, 5])
def test_stage_inputs_on_a_worker_thread_give_the_same_values(every):
    """The next stage's inputs computed on a worker thread while the kernel runs
    (StageSolver.stages) are the inputs computed in line: the same value function, bit for
    bit, and the same stages in the same order."""
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import load_rider

    params = load_rider("trained-amateur").apply(Params())  # a long-ride decline: bands
    mesh = _mesh()
    grid = StateGrid.build(COARSE, params)
    ref = 4000.0 + mesh.nodes_m[1:] / 0.5  # late in a ride: bands, tables built on the way
    stores = []
    for prefetch in (False, True):
        solver = StageSolver(mesh, grid, COARSE, params, ref)
        solver.prefetch = prefetch
        order = list(range(mesh.n_intervals - 1, -1, -1))
        assert [i for i, _ in solver.stages(order)] == order
        stores.append(ValueStore(StageSolver(mesh, grid, COARSE, params, ref), every))
        stores[-1].solver.prefetch = prefetch
        stores[-1].run(lambda *a: None)
    for node in range(mesh.n_intervals + 1):
        assert np.array_equal(stores[0][node], stores[1][node])


def test_the_kernels_threads_are_measured_again_and_change_no_value(params):
    from ebike_ocp.dp.backward_pass import _ThreadChoice

    choice = _ThreadChoice(None)
    runs = []
    for _ in range(8 * choice.RECHECK):
        runs.append(choice.next())
        choice.record(1e-3 * runs[-1])  # one thread the faster
    if len(choice.options) > 1:  # trials alternate the options, at the start and again later
        assert runs[:4] == [1, choice.options[1], 1, choice.options[1]]
        late = runs[choice.RECHECK + 2 * choice.TRIAL + 1:]
        assert set(late) == set(choice.options)  # measured again
        assert choice.most_used == 1
        assert choice.trials >= 3 and choice.every > choice.RECHECK  # less often as it holds
        assert runs.count(choice.options[1]) < 0.03 * len(runs)
    assert sum(choice.used.values()) == len(runs)
    assert _ThreadChoice(1).next() == 1
    mesh = _mesh()
    grid = StateGrid.build(COARSE, params)
    values = [backward(mesh, grid, DPSettings(**{**COARSE.to_dict(), "threads": t}), params)
              for t in (1, 2)]
    assert np.array_equal(values[0], values[1])


def test_the_thread_choice_times_whole_stages_within_a_run(params, monkeypatch):
    # from one stage's start to the next's (the kernel and the wait for the next inputs),
    # never across two runs of stages (the backward pass, then a block recomputed later)
    mesh = _mesh()
    grid = StateGrid.build(COARSE, params)
    solver = StageSolver(mesh, grid, COARSE, params)
    timed: list[float] = []
    monkeypatch.setattr(solver.threads, "record", timed.append)
    store = ValueStore(solver, 5).run(lambda *a: None)
    assert len(timed) == mesh.n_intervals - 1 and min(timed) > 0.0
    timed.clear()
    store[1]  # the block of nodes 0..5 recomputed: stages 4..1, three of them timed
    assert len(timed) == 3
