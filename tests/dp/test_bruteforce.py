"""The compiled backward pass against a plain reference DP, and the DP against brute-force
enumeration of every control sequence on the same control grid."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.dp import DPSettings, DPTable, StateGrid, backward, forward
from ebike_ocp.dp.table import interpolate
from ebike_ocp.dp.transitions import candidates
from ebike_ocp.mesh import MeshInputs
from ebike_ocp.model.drivetrain import CADENCE_MODELS
from ebike_ocp.params import Params

TINY = DPSettings(dv_mps=2.6, dsof=0.25, dsoc=0.25, dp_rider_w=250.0, forward_v_refine=1)


def tiny_mesh(grades=(0.04, -0.05, 0.08), dx=125.0) -> MeshInputs:
    n = len(grades)
    nodes = np.arange(n + 1) * dx
    elev = np.concatenate([[0.0], np.cumsum(np.asarray(grades) * dx)])
    return MeshInputs(nodes, elev, np.asarray(grades, float), np.zeros(n))


def reference_backward(mesh: MeshInputs, grid: StateGrid, p: Params) -> np.ndarray:
    """The Bellman recursion written plainly: every grid state, every candidate."""
    cad = CADENCE_MODELS["smooth"]
    n = mesh.n_intervals
    V = np.zeros((n + 1, *grid.shape))
    for i in range(n - 1, -1, -1):
        for a, v in enumerate(grid.v):
            for b, sof in enumerate(grid.sof):
                for c, soc in enumerate(grid.soc):
                    cand = candidates(v, sof, soc, grid.v, grid.p_rider, mesh.grade[i], 0.0,
                                      mesh.dx_m, cad, p,
                                      sustained_offsets_w=TINY.sustained_offsets_w)
                    iv1 = np.broadcast_to(np.arange(len(grid.v))[:, None], cand.sof1.shape)
                    to_go = interpolate(V[i + 1], [(iv1, None), (cand.sof1, grid.sof),
                                                   (cand.soc1, grid.soc)])
                    cost = np.where(cand.feasible, cand.dt_s + to_go, np.inf)
                    V[i, a, b, c] = cost.min()
    return V


def test_kernel_matches_reference_dp(params):
    mesh = tiny_mesh()
    grid = StateGrid.build(TINY, params)
    fast = backward(mesh, grid, TINY, params)
    ref = reference_backward(mesh, grid, params)
    assert np.array_equal(np.isinf(fast), np.isinf(ref))
    fin = np.isfinite(ref)
    assert np.allclose(fast[fin], ref[fin], rtol=2e-6, atol=1e-3)


def brute_force(mesh: MeshInputs, grid: StateGrid, p: Params, state) -> float:
    """Minimum time over all control sequences (next speed on the grid, rider power from the
    candidate set) with the exact segment model and no interpolation at all."""
    cad = CADENCE_MODELS["smooth"]
    best = np.inf
    frontier = [(0.0, *state)]
    for i in range(mesh.n_intervals):
        nxt = []
        for t, v, sof, soc in frontier:
            c = candidates(v, sof, soc, grid.v, grid.p_rider, mesh.grade[i], 0.0, mesh.dx_m,
                           cad, p, sustained_offsets_w=TINY.sustained_offsets_w)
            for r, k in zip(*np.nonzero(c.feasible), strict=True):
                nxt.append((t + c.dt_s[r, k], c.v1[r, k], c.sof1[r, k], c.soc1[r, k]))
        frontier = nxt
    for t, *_ in frontier:
        best = min(best, t)
    return best, len(frontier)


def test_dp_against_brute_force(params):
    mesh = tiny_mesh()
    grid = StateGrid.build(TINY, params)
    V = backward(mesh, grid, TINY, params)
    table = DPTable(V, grid, mesh.nodes_m, mesh.grade, mesh.headwind_mps, params, TINY)
    # every level of each factor twice (speed, fatigue, charge), half the full product's
    # eight brute-force enumerations (each over a thousand sequences)
    for state in [(grid.v[1], 0.0, 1.0), (grid.v[1], 0.5, 0.25), (grid.v[3], 0.5, 1.0),
                  (grid.v[3], 0.0, 0.25)]:
        opt, n_seq = brute_force(mesh, grid, params, state)
        assert n_seq > 1000  # it did enumerate
        # the DP's feedback ride over the same segment model: decisions at the actual state
        t, (v, sof, soc) = 0.0, state
        for i in range(mesh.n_intervals):
            d = table.decide(i, v, sof, soc)
            t += d.predicted["dt_s"]
            v, sof, soc = d.v_target_mps, d.predicted["sof"], d.predicted["soc"]
        assert t >= opt - 1e-6  # brute force is exhaustive over the same controls
        assert t == pytest.approx(opt, rel=0.01)  # and the DP finds (nearly) the optimum
        # the value function at a grid state bounds the optimum from above (conservative
        # interpolation) but not by much on this tiny problem
        vs = float(table.value_at(0, *state))
        assert vs >= opt - 1e-3 and vs == pytest.approx(opt, rel=0.03)


def test_forward_pass_on_tiny_problem(params):
    mesh = tiny_mesh()
    grid = StateGrid.build(TINY, params)
    V = backward(mesh, grid, TINY, params)
    table = DPTable(V, grid, mesh.nodes_m, mesh.grade, mesh.headwind_mps, params, TINY)
    ride = forward(table, mesh, TINY, params)
    assert np.all(np.isfinite(ride["states"]))
    assert ride["states"][-1, 0] == pytest.approx(V[0].min(), rel=0.2)
