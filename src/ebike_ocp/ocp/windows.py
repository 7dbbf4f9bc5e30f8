"""A refined mesh solved in windows: only the stretches around the intervals the audit cut.

The refinement cuts a few hundred of the first mesh's intervals (on the century 239 of 1,821,
in 8 stretches near the speed cap); solving the whole refined mesh again for them spent most
of the default plan's time on road the cut does not touch. Here each stretch of cut intervals,
widened by :data:`WINDOW_MARGIN_INTERVALS` of the mesh's intervals on each side, is solved
alone on the refined nodes: its first state is the plan's state there (fixed, as a route's
start is) and so is its last (v, SOF, SOC and the motor's temperature held at the plan's
values), so that the stitched plan stays continuous and the rest of the ride is unchanged.
Outside the windows the refined mesh's intervals are the mesh's own and keep their solution,
multipliers and constraint values exactly.

What it gives up: a window cannot move charge or fatigue to the rest of the ride, so the plan
is locally optimal on each window with its ends held, not on the whole refined mesh. On the
century's default plan that costs 0.4 s of 16,277 s against the refined mesh solved whole,
for a tenth of its time (docs/performance.md); ``--accurate`` solves the refined meshes whole.

The windows share the reference times of the long-ride decline with the rest of the plan (the
mesh's, carried onto the refined intervals), so the plan is one fixed point of it; the caller
converges that fixed point on the mesh first (:func:`ebike_ocp.ocp.solve.solve_route`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ebike_ocp.mesh import MeshInputs
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.transcription import (
    N_CONTROLS,
    Transcription,
    constraint_bounds,
    variable_bounds,
)

#: Intervals of the mesh added on each side of a run of cut intervals. On the century's
#: default plan: 10 -> 8 windows, 1,205 refined intervals, 16,277.22 s; 20 -> 6 windows,
#: 1,344 intervals; the whole refined mesh 16,276.83 s (all after the mesh's fixed point).
WINDOW_MARGIN_INTERVALS = 10


def window_runs(cut: np.ndarray, margin: int = WINDOW_MARGIN_INTERVALS) -> np.ndarray:
    """The windows (k, 2) as [first, end) interval indices of the mesh: each run of ``cut``
    intervals widened by ``margin`` on both sides (within the route), overlapping ones
    merged."""
    cut = np.asarray(cut, dtype=bool)
    n = cut.size
    marked = np.zeros(n + 1, dtype=int)
    at = np.flatnonzero(cut)
    np.add.at(marked, np.maximum(at - margin, 0), 1)  # a window opens ...
    np.add.at(marked, np.minimum(at + margin + 1, n), -1)  # ... and closes
    inside = np.cumsum(marked[:-1]) > 0
    edges = np.flatnonzero(np.diff(np.r_[0, inside.astype(int), 0]))
    return edges.reshape(-1, 2)


@dataclass(frozen=True)
class Window:
    """One window on the refined mesh: its intervals [first, end) and its own mesh."""

    first: int
    end: int
    mesh: MeshInputs

    @property
    def n_intervals(self) -> int:
        return self.end - self.first


@dataclass
class WindowedSolve:
    """The refined mesh's solution stitched from its windows (``raw`` in the layout of
    :func:`~ebike_ocp.ocp.solve.solve_mesh`'s result: w, g, multipliers, bounds, stats) and
    what the windows took."""

    raw: dict[str, Any]
    iterations: int
    build_time_s: float
    record: dict[str, Any]
    success: bool


def window_mesh(fine: MeshInputs, first: int, end: int) -> MeshInputs:
    """Intervals [first, end) of ``fine`` as a mesh of their own (its arrays sliced: the
    same grades and winds at the same collocation points)."""

    def rows(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else a[first:end]

    return MeshInputs(fine.nodes_m[first:end + 1], fine.elevation_m[first:end + 1],
                      fine.grade[first:end], fine.headwind_mps[first:end],
                      rows(fine.grade_points), rows(fine.headwind_points))


def windows_on(mesh: MeshInputs, cut: np.ndarray, fine: MeshInputs,
               margin: int = WINDOW_MARGIN_INTERVALS) -> list[Window]:
    """The windows of ``fine`` (a refinement of ``mesh``) around ``mesh``'s ``cut``
    intervals (:func:`window_runs`)."""
    out = []
    for a, b in window_runs(cut, margin):
        first, end = np.searchsorted(fine.nodes_m, mesh.nodes_m[[a, b]])
        out.append(Window(int(first), int(end), window_mesh(fine, int(first), int(end))))
    return out


SOC = 2  # the state of charge's row among the states (v, SOF, SOC, T_m)


def _vector_rows(tr: Transcription, first: int, end: int) -> slice:
    """The variables of intervals [first, end) of ``tr`` (after its first node's state)."""
    return slice(tr.n_states + tr.n_w * first, tr.n_states + tr.n_w * end)


def _soc_entries(tr: Transcription, first: int) -> np.ndarray:
    """Where the SOC sits in ``tr``'s variables after the node ``first``: at the collocation
    points of the intervals from ``first`` on (a Radau interval's last point is its end
    node; a Legendre interval's end node follows them), and at the start if ``first`` is 0."""
    ns, d = tr.n_states, tr.scheme.degree
    points = N_CONTROLS + ns * np.arange(d + (0 if tr.radau else 1)) + SOC
    blocks = tr.n_states + tr.n_w * np.arange(first, tr.n_intervals)
    out = (blocks[:, None] + points[None, :]).ravel()
    return np.r_[SOC, out] if first == 0 else out


def _held_bounds(trw: Transcription, x_start: np.ndarray, x_end: np.ndarray,
                 soc_headroom: float, settings: OcpSettings) -> tuple[np.ndarray, np.ndarray]:
    """A window's variable bounds: the route's, with its first state fixed and its last held
    (physical values in ``x_start``, ``x_end``: every state the NLP carries), the SOC at the
    end at least the plan's and at most ``soc_headroom`` above it."""
    lbx, ubx = variable_bounds(trw, x_start[:3], None, settings.sof_max)
    xs = trw.scaling.state
    lbx[:trw.n_states] = ubx[:trw.n_states] = x_start / xs
    last = trw.node_state_slice(trw.n_intervals)
    lbx[last] = ubx[last] = x_end / xs
    ubx[last.start + SOC] = (x_end[SOC] + soc_headroom) / xs[SOC]
    return lbx, ubx


def _solve_window(tr: Transcription, win: Window, now: dict[str, np.ndarray],
                  reference: np.ndarray | None, settings: OcpSettings,
                  build: Callable[[int], Transcription]) -> tuple[dict[str, Any], float]:
    """One window solved primal-dual warm from ``now`` (the refined mesh's w, lam_x, lam_g as
    stitched so far): IPOPT's raw result on the window's NLP and its build time."""
    trw = build(win.n_intervals)
    rows = _vector_rows(tr, win.first, win.end)
    node = tr.node_state_slice(win.first)
    w0 = np.concatenate([now["w"][node], now["w"][rows]])
    lam_x0 = np.concatenate([np.zeros(tr.n_states), now["lam_x"][rows]])
    lam_g0 = now["lam_g"][tr.n_g * win.first: tr.n_g * win.end]
    xs = tr.scaling.state
    after = _soc_entries(tr, win.end)  # the SOC after the window's last node
    headroom = 1.0 - float(np.max(now["w"][after], initial=0.0)) * xs[SOC]
    lbx, ubx = _held_bounds(trw, now["w"][node] * xs,
                            now["w"][tr.node_state_slice(win.end)] * xs, max(headroom, 0.0),
                            settings)
    lbg, ubg = constraint_bounds(trw)
    grades, winds = win.mesh.point_inputs(trw.scheme.degree)
    par = trw.parameter_vector(grades, winds, h_m=win.mesh.h_m,
                               elapsed_s=None if reference is None
                               else reference[win.first:win.end])
    raw = ipopt.run(trw.solver, {"p": par, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg,
                                 "x0": np.clip(w0, lbx, ubx), "lam_x0": lam_x0,
                                 "lam_g0": lam_g0})
    return raw, trw.build_time_s


def solve_in_windows(tr: Transcription, fine: MeshInputs, windows: list[Window],
                     start: dict[str, np.ndarray], bounds: dict[str, np.ndarray],
                     reference: np.ndarray | None, settings: OcpSettings,
                     build: Callable[[int], Transcription]) -> WindowedSolve:
    """Solve each window of the refined mesh ``fine`` (NLP ``tr``), first to last, and stitch
    the answers into ``start`` (the mesh's solution carried onto ``fine``: w, lam_x, lam_g,
    exact outside the windows). A window may end with more charge than the plan had there
    (within what the battery holds on the rest of the ride): the SOC of the rest is raised by
    as much, which its dynamics allow (dSOC/ds does not depend on SOC, Eq. 6). Held
    exactly instead, a window that needs less energy on its finer mesh than the plan had
    spent there had to burn the difference: on the climb with the EU pedelec, assist against
    the brake in 35 intervals. ``bounds``: the whole NLP's lbx, ubx, lbg, ubg; ``reference``:
    each refined interval's reference time for the long-ride decline (None: no decline);
    ``build(n)``: a warm-start NLP of n intervals. Stops at the first window that fails."""
    now = {k: np.array(start[k], dtype=float) for k in ("w", "lam_x", "lam_g")}
    w, lam_x, lam_g = now["w"], now["lam_x"], now["lam_g"]
    iterations, build_s, solve_s = 0, 0.0, 0.0
    statuses: list[str] = []
    success = True
    for win in windows:
        raw, built_s = _solve_window(tr, win, now, reference, settings, build)
        iterations += raw["iterations"]
        build_s += built_s
        solve_s += raw["solve_time_s"]
        statuses.append(raw["return_status"])
        if not raw["success"]:
            success = False
            break
        end_soc = w[tr.node_state_slice(win.end)][SOC]
        rows = _vector_rows(tr, win.first, win.end)
        w[rows], lam_x[rows] = raw["w"][tr.n_states:], raw["lam_x"][tr.n_states:]
        lam_g[tr.n_g * win.first: tr.n_g * win.end] = raw["lam_g"]
        rise = w[tr.node_state_slice(win.end)][SOC] - end_soc
        after = _soc_entries(tr, win.end)
        w[after] += rise  # the rest of the ride with the charge the window saved
    worst = next((s for s in statuses if s not in ipopt.CONVERGED), None)
    stats = {"iter_count": iterations, "success": success,
             "return_status": worst or max(statuses, key=list(ipopt.CONVERGED).index)}
    raw_out = {"w": w, "lam_x": lam_x, "lam_g": lam_g, "stats": stats,
               "return_status": stats["return_status"], "iterations": iterations,
               "success": success, "solve_time_s": solve_s, "guess_time_s": 0.0,
               "elapsed_s": reference, **bounds}
    record = {"count": len(windows), "margin_intervals": WINDOW_MARGIN_INTERVALS,
              "intervals": int(sum(win.n_intervals for win in windows)),
              "of_intervals": fine.n_intervals,
              "spans_m": [[float(win.mesh.nodes_m[0]), float(win.mesh.nodes_m[-1])]
                          for win in windows],
              "iterations": int(iterations), "statuses": statuses,
              "ends": "held at the plan's states (the SOC at least the plan's)"}
    return WindowedSolve(raw_out, iterations, build_s, record, success)
