"""The audit's integration steps: each interval cut at the road's cell edges, each piece in
equal steps of at most the step length (the audit's rides against a fine reference:
tests/ocp/test_along_road.py, beside the plan it rides)."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ebike_ocp.mesh import Road
from ebike_ocp.ocp.refine import ride_steps


def _road(cell_m: float, n: int, seed: int) -> Road:
    rng = np.random.default_rng(seed)
    return Road(edges_m=cell_m * np.arange(n + 1), grade=rng.normal(0.0, 0.05, n),
                headwind_mps=rng.normal(0.0, 2.0, n))


@settings(max_examples=60, deadline=None)
@given(cell_m=st.floats(3.0, 30.0), n_cells=st.integers(3, 60),
       cuts=st.lists(st.floats(0.01, 0.99), min_size=1, max_size=12, unique=True),
       step_m=st.floats(0.5, 5.0), seed=st.integers(0, 10))
@example(cell_m=3.6, n_cells=9, cuts=[1.0 / 3.0], step_m=1.0, seed=0)  # a node 2e-15 m off
def test_steps_cover_each_interval_and_never_straddle_a_cell_edge(
        cell_m: float, n_cells: int, cuts: list[float], step_m: float, seed: int) -> None:
    road = _road(cell_m, n_cells, seed)
    end = float(road.edges_m[-1])
    inner = np.unique(end * np.asarray(cuts))
    inner = inner[np.r_[True, np.diff(inner) > 1e-3]]  # a mesh's intervals are not 0 m long
    nodes = np.r_[0.0, inner[(inner > 1e-3) & (inner < end - 1e-3)], end]
    steps = ride_steps(nodes, road, step_m)
    n = len(nodes) - 1
    assert np.all(steps.h_m[steps.h_m > 0.0] > 1e-6)  # no sliver steps
    assert steps.h_m.shape[1] == n and np.all(steps.count >= 1)
    np.testing.assert_allclose(steps.h_m.sum(axis=0), np.diff(nodes), rtol=1e-12, atol=1e-9)
    rows = np.arange(steps.h_m.shape[0])[:, None]
    live = rows < steps.count[None, :]
    assert np.all(steps.h_m[live] > 0.0) and np.all(steps.h_m[~live] == 0.0)
    assert np.all(steps.h_m[live] <= step_m * (1.0 + 1e-9))
    # each step lies inside one road cell, and carries that cell's grade and wind
    start = nodes[:-1][None, :] + np.cumsum(steps.h_m, axis=0) - steps.h_m
    mid = start + 0.5 * steps.h_m
    cell_of_start = np.searchsorted(road.edges_m, start + 1e-9, side="right")
    cell_of_end = np.searchsorted(road.edges_m, start + steps.h_m - 1e-9, side="right")
    assert np.all((cell_of_start == cell_of_end)[live])
    grade, wind = road.at(mid)
    np.testing.assert_array_equal(steps.grade[live], grade[live])
    np.testing.assert_array_equal(steps.headwind_mps[live], wind[live])
