"""The backward step of the DP, compiled with numba: one stage, all states, all controls.

For a state (v0, SOF0, SOC0) on the grid and a control (v1 on the speed grid, a rider-power
candidate), the next state is (v1, SOF1, SOC0 + dSOC): v1 is a grid point, SOF1 depends on
(v0, v1, P_rider, SOF0) only and dSOC on (v0, v1, P_rider, stage) only. So the cost-to-go is
interpolated bilinearly in (SOF, SOC), the SOC part being a shift of a whole SOC row by
dSOC / h_SOC cells, which the innermost loop runs over contiguously.

Infeasible is +inf throughout. A weight that is exactly zero never multiplies a corner (the
branches below), so inf * 0 = nan cannot arise, and an interpolation touching an infeasible
corner with a positive weight is infeasible (conservative at the edge of the feasible set).
No fast-math: every operation is IEEE, in the order written. With LLVM's fast-math flags
(contraction to FMA, reassociation) a kernel compiled in the process and the same kernel loaded
from numba's cache gave different roundings (1-2 float32 ulps in 9 % of the values of a
stage), so a first run and the runs after it planned differently (mt-tam-climb with the default
rider: 1,773.717 s against 1,773.700 s); the flags bought no speed (the kernel waits on memory,
2.52 against 2.65 ms a stage at the default grid, measured together).
"""

from __future__ import annotations

import types
from typing import Any

import numpy as np
from numba import njit, prange

NO_SOC_SHIFT = np.inf  # marks an infeasible (v0, v1, rider) combination in the shift arrays
FAST: set[str] = set()  # no fast-math flags (above)


@njit(inline="always", fastmath=FAST, cache=True)
def _relax(out, ob, V, vb, n_soc, a, s, d):  # pragma: no cover - compiled
    """out[ob + i] = min(out[ob + i], d + V at (the SOF row starting at vb, blended with the
    next row by a) shifted by s SOC cells), for the i where the shifted SOC is on the grid,
    and the full battery's value where a charge takes it past full (it stops at full, the
    surplus braked: ``transitions.battery_split``); below empty nothing.

    Indices are unsigned so numba emits no negative-index wrap-around and LLVM vectorises
    the loops (about six times faster than with signed indices).
    """
    k = int(np.floor(s))
    b = np.float32(s - k)
    lo = max(0, -k)
    hi = min(n_soc, n_soc - k - (1 if b > 0 else 0))
    if hi > lo:
        _blend_min(out, np.uint64(ob + lo), V, np.uint64(vb + k + lo), np.uint64(n_soc),
                   np.uint64(hi - lo), np.float32(a), b, d)
    if k >= 0 and hi < n_soc:  # past full: the top cell's value
        top = vb + n_soc - 1
        a32 = np.float32(a)
        v_top = ((np.float32(1.0) - a32) * V[top] + a32 * V[top + n_soc] if a32 > 0
                 else V[top])
        for i in range(max(hi, 0), n_soc):
            out[ob + i] = min(out[ob + i], d + v_top)


@njit(inline="always", fastmath=FAST, cache=True)
def _blend_min(out, o, V, x, row, n, a32, b, d):  # pragma: no cover - compiled
    """out[o + t] = min(out[o + t], d + the bilinear blend of V at x + t (weight 1 - a32),
    x + row + t (a32) and their next cells (b)), t < n: both kernels' innermost loop (every
    index unsigned, see :func:`_relax`)."""
    ca = np.float32(1.0) - a32
    cb = np.float32(1.0) - b
    x1 = x + np.uint64(1)
    y = x + row
    y1 = y + np.uint64(1)
    if a32 > 0:
        if b > 0:
            for t in range(n):
                r0 = ca * V[x + t] + a32 * V[y + t]
                r1 = ca * V[x1 + t] + a32 * V[y1 + t]
                out[o + t] = min(out[o + t], d + cb * r0 + b * r1)
        else:
            for t in range(n):
                out[o + t] = min(out[o + t], d + ca * V[x + t] + a32 * V[y + t])
    else:
        if b > 0:
            for t in range(n):
                out[o + t] = min(out[o + t], d + cb * V[x + t] + b * V[x1 + t])
        else:
            for t in range(n):
                out[o + t] = min(out[o + t], d + V[x + t])


# Serial (its prange runs as range): the tests' reference, whose parallel compilation cost a
# fresh clone's test run 6.6 s and bought nothing there.
@njit(fastmath=FAST, cache=True)
def reference_stage(Vn3, dt, J, A, S, Jf, Af, Sf, coast_ok, out3):  # pragma: no cover - compiled
    """One backward step, state by state with the SOC range of each control cut to the grid
    (a charge past full taken at full, :func:`_relax`; the kernel before
    :func:`backward_stage`; the tests hold that one to it):
    ``out3[v0, sof0, soc0]`` = min over controls of dt + V_next.

    Vn3 (n_v, n_sof, n_soc) float32, C-contiguous: the next node's value; dt (n_v, n_v):
    segment time; J, A (n_v, n_v, n_r, n_sof): SOF1 cell index (-1: infeasible) and weight,
    rider-power grid; S (n_v, n_v, n_r): dSOC in SOC cells (inf: infeasible); Jf, Af, Sf
    (n_v, n_v, n_sof): the same for the fatigue-limited rider power; coast_ok (n_v, n_v):
    where 'coast and brake' (rider and motor off, SOC unchanged) is a candidate; it uses the
    rider grid's first column (P_rider = 0).
    """
    n_v, n_sof, n_soc = Vn3.shape
    n_r = J.shape[2]
    V = Vn3.ravel()
    out = out3.ravel()
    plane = n_sof * n_soc
    for task in prange(n_v * n_sof):
        iv0 = task // n_sof
        isof = task - iv0 * n_sof
        ob = task * n_soc
        for i in range(n_soc):
            out[ob + i] = np.inf
        for iv1 in range(n_v):
            d = np.float32(dt[iv0, iv1])
            base = iv1 * plane
            for ir in range(n_r):
                j = J[iv0, iv1, ir, isof]
                s = S[iv0, iv1, ir]
                if j >= 0 and s < 1e30:
                    _relax(out, ob, V, base + j * n_soc, n_soc, A[iv0, iv1, ir, isof], s, d)
            j = Jf[iv0, iv1, isof]
            s = Sf[iv0, iv1, isof]
            if j >= 0 and s < 1e30:
                _relax(out, ob, V, base + j * n_soc, n_soc, Af[iv0, iv1, isof], s, d)
            if coast_ok[iv0, iv1]:
                j = J[iv0, iv1, 0, isof]
                if j >= 0:
                    _relax(out, ob, V, base + j * n_soc, n_soc, A[iv0, iv1, 0, isof], 0.0, d)


#: SOC rows of the kernel's output are padded to a multiple of this many cells (the vector
#: width of AVX-512 in float32): every relaxation is then whole vectors, no scalar remainder.
LANES = 16


@njit(inline="always", fastmath=FAST, cache=True)
def _relax_row(out, o0, V, x0, n, row, a, s, d):  # pragma: no cover - compiled
    """out[o0 + i] = min(out[o0 + i], d + V interpolated at (the SOF row starting at x0,
    blended with the next row, ``row`` cells on, by a) shifted by s SOC cells), i < n.

    No bounds: the value rows are padded (:func:`backward_stage`) with inf below an empty
    battery, so where the shifted SOC leaves the grid there a positive weight meets inf and
    out keeps its value, as the range cut of :func:`_relax` does; above a full one with the
    full battery's value, as :func:`_relax` takes it past full."""
    k = int(np.floor(s))
    b = np.float32(s - k)
    _blend_min(out, np.uint64(o0), V, np.uint64(x0 + k), np.uint64(row), np.uint64(n),
               np.float32(a), b, d)


@njit(parallel=True, nogil=True, fastmath=FAST, cache=True)
def backward_stage(Vp3, pad, dt, J, A, S, Jf, Af, Sf, coast_ok, outp3):  # pragma: no cover
    """One backward step: ``outp3[v0, sof0, soc0]`` = min over controls of dt + V_next.

    Vp3 (n_v, n_sof, W) float32: the next node's value, each SOC row starting ``pad`` cells
    in, inf before it and its last cell repeated after it (``backward_pass.padded_rows``;
    ``pad`` at least the largest SOC shift down, W at least
    ``pad`` + n_out + the largest shift up + 2); outp3 (n_v, n_sof, n_out), n_out a multiple
    of :data:`LANES` at least n_soc (the cells past n_soc are scratch). The other arrays as in
    :func:`reference_stage`. One speed v0 a task: its output block and the next node's plane
    of one v1 (about 10 kB each at the default grid) stay in the L1 cache while every control
    to that v1 is relaxed, one rider power at a time over every SOF0. The same values as
    :func:`reference_stage` up to float32 rounding (tests/dp/test_kernel.py). It releases the
    GIL: the next stage's inputs are computed on another thread meanwhile
    (:meth:`~ebike_ocp.dp.backward_pass.StageSolver.stages`).
    """
    n_v, n_sof, w = Vp3.shape
    n_out = outp3.shape[2]
    n_r = J.shape[2]
    V = Vp3.ravel()
    out = outp3.ravel()
    plane = n_sof * w
    for iv0 in prange(n_v):
        ob0 = iv0 * n_sof * n_out
        for i in range(n_sof * n_out):
            out[ob0 + i] = np.inf
        for iv1 in range(n_v):
            d = np.float32(dt[iv0, iv1])
            base = iv1 * plane + pad
            for ir in range(n_r):
                s = S[iv0, iv1, ir]
                if s < 1e30:
                    for isof in range(n_sof):
                        j = J[iv0, iv1, ir, isof]
                        if j >= 0:
                            _relax_row(out, ob0 + isof * n_out, V, base + j * w, n_out, w,
                                       A[iv0, iv1, ir, isof], s, d)
            for isof in range(n_sof):
                j = Jf[iv0, iv1, isof]
                s = Sf[iv0, iv1, isof]
                if j >= 0 and s < 1e30:
                    _relax_row(out, ob0 + isof * n_out, V, base + j * w, n_out, w,
                               Af[iv0, iv1, isof], s, d)
            if coast_ok[iv0, iv1]:
                for isof in range(n_sof):
                    j = J[iv0, iv1, 0, isof]
                    if j >= 0:
                        _relax_row(out, ob0 + isof * n_out, V, base + j * w, n_out, w,
                                   A[iv0, iv1, 0, isof], 0.0, d)


def _without_threads(kernel: Any, name: str) -> Any:
    """``kernel``'s Python function compiled again without parallel loops (``prange`` runs
    as ``range``), under its own name (numba caches by name: the two compilations do not
    share a cache file). The same operations in the same order, so the same bits
    (tests/dp/test_kernel.py). Where the kernel runs on one thread (2 cores,
    ``backward_pass.ONE_THREAD_UP_TO_CORES``) this is the one called, for two reasons
    measured on the paper's grid: a fresh clone's first ``dp`` compiled the parallel kernel
    for about 20 s (25.7-30.1 s against 7.7 s warm, on mt-tam-climb at dx 500 m), the serial
    one in about 2.4 s; and on one thread it needs no thread pool (a synthetic stage 11.3
    against 12.5 ms; whole backward passes the same within the machine's noise)."""
    f = kernel.py_func
    g = types.FunctionType(f.__code__, f.__globals__, name, f.__defaults__, f.__closure__)
    g.__qualname__ = name
    g.__doc__ = f"{kernel.__name__} on one thread: see :func:`_without_threads`."
    return njit(nogil=True, fastmath=FAST, cache=True)(g)


backward_stage_one_thread = _without_threads(backward_stage, "backward_stage_one_thread")


@njit(inline="always", cache=True)
def _corners(values, j0, j1, j2, w0, w1, w2, n0, n1, n2):  # pragma: no cover - compiled
    """The trilinear interpolation of ``values`` in one cell (:func:`trilinear`)."""
    total = 0.0
    for corner in range(8):
        b0 = corner & 1
        b1 = (corner >> 1) & 1
        b2 = (corner >> 2) & 1
        w = 1.0
        w = w * (w0 if b0 else 1.0 - w0)
        w = w * (w1 if b1 else 1.0 - w1)
        w = w * (w2 if b2 else 1.0 - w2)
        if w > 0:
            i0 = min(j0 + 1, n0 - 1) if b0 else j0
            i1 = min(j1 + 1, n1 - 1) if b1 else j1
            i2 = min(j2 + 1, n2 - 1) if b2 else j2
            total = total + w * np.float64(values[i0, i1, i2])
    return total


@njit(cache=True)  # table.interpolate's float64 operations, in its order
def trilinear(values, j0, j1, j2, w0, w1, w2, n0, n1, n2, ok, out):  # pragma: no cover
    """out[e] = the trilinear interpolation of ``values`` (float32, 3-D) at the cells
    (j0, j1, j2)[e] with weights (w0, w1, w2)[e] of the upper corners, inf where not ok[e]:
    for each of the 8 corners (axis 0 the lowest bit) the product of its weights, in axis
    order, times the corner's value, summed in corner order over the corners of positive
    weight; the upper index clamped to the grid. Bit for bit what the numpy loop of
    :func:`ebike_ocp.dp.table.interpolate` computes (the tests compare them)."""
    for e in range(out.shape[0]):
        if not ok[e]:
            out[e] = np.inf
            continue
        out[e] = _corners(values, j0[e], j1[e], j2[e], w0[e], w1[e], w2[e], n0, n1, n2)


@njit(inline="always", cache=True)
def _cell(x, g0, h, n):  # pragma: no cover - compiled
    """(j, a, valid) of x on a uniform grid: :func:`ebike_ocp.dp.table._cells`'s float64
    operations (the snap to a grid point within 1e-9 cells, the top point (n - 1, 0))."""
    s = (x - g0) / h
    if not np.isfinite(s):
        return 0, 0.0, False
    r = np.rint(s)  # numpy's round: half to even
    if abs(s - r) < 1e-9:
        s = r
    f = np.floor(s)
    a = s - f
    if f >= 0 and (f < n - 1 or (f == n - 1 and a == 0)):
        return int(f), a, True
    return 0, 0.0, False


@njit(cache=True)
def trilinear_at(values, x0, x1, x2, g0, h0, g1, h1, g2, h2, out):  # pragma: no cover
    """out[e] = :func:`trilinear` of ``values`` at the point (x0, x1, x2)[e] on the uniform
    grids from g0, g1, g2 spaced h0, h1, h2 (the sizes are ``values``'s), its cells found
    as :func:`ebike_ocp.dp.table._cells` finds them: table.interpolate bit for bit."""
    n0, n1, n2 = values.shape
    for e in range(out.shape[0]):
        j0, w0, ok0 = _cell(x0[e], g0, h0, n0)
        j1, w1, ok1 = _cell(x1[e], g1, h1, n1)
        j2, w2, ok2 = _cell(x2[e], g2, h2, n2)
        if ok0 and ok1 and ok2:
            out[e] = _corners(values, j0, j1, j2, w0, w1, w2, n0, n1, n2)
        else:
            out[e] = np.inf


@njit(cache=True)  # table._cells's float64 operations
def sof_cells(x, ok, g0, h, n, J, A):  # pragma: no cover - compiled
    """J[e], A[e] = the cell index (int32, -1 where not ``ok[e]`` or off the uniform grid of
    ``n`` points from ``g0`` spaced ``h``) and the upper corner's weight (float32, 0 where
    J < 0) of x[e]: :func:`ebike_ocp.dp.table._cells` (values within 1e-9 cells of a grid
    point snap onto it, the top point is (n - 1, 0)) and the masks of
    :func:`ebike_ocp.dp.backward_pass._sof_cells`, in one pass."""
    for e in range(x.shape[0]):
        j, a, valid = _cell(x[e], g0, h, n)
        if ok[e] and valid:
            J[e] = j
            A[e] = np.float32(a)
        else:
            J[e] = -1
            A[e] = np.float32(0.0)
