"""A refined mesh solved in windows: only the stretches around the intervals the audit cut.

The refinement cuts a few hundred of the first mesh's intervals (on the century 239 of 1,821,
in 8 stretches near the speed cap); solving the whole refined mesh again for them spent most
of the default plan's time on road the cut does not touch. Here each stretch of cut intervals,
widened by :data:`WINDOW_MARGIN_INTERVALS` of the mesh's intervals on each side, is solved
alone on the refined nodes: its first state is the plan's state there (fixed, as a route's
start is) and its last is held (the speed at the plan's, the SOF and the motor's temperature
at most the plan's, the SOC at least the plan's), so that the stitched plan stays continuous.
Outside the windows the refined mesh's intervals are the mesh's own and keep their solution
and multipliers, except that a window ending with more charge, less fatigue or a cooler
motor than the plan had there passes it on: the rest of the ride is carried on from it
(:func:`carry_on`, exact for states whose rates are affine in themselves).

What it gives up: a window cannot move charge or fatigue to the rest of the ride, so the plan
is locally optimal on each window with its ends held, not on the whole refined mesh. On the
century's default plan that costs 0.4 s of 16,277 s against the refined mesh solved whole,
whose time the windows take a quarter of (0.46 against 1.79 s, builds included; closing the
fixed point first adds 0.7 s: docs/performance.md); ``--accurate`` solves them whole.

The windows share the reference times of the long-ride decline with the rest of the plan (the
mesh's, carried onto the refined intervals), so the plan is one fixed point of it; the caller
converges that fixed point on the mesh first (:func:`ebike_ocp.ocp.solve.solve_route`).
"""

from __future__ import annotations

import dataclasses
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
    step_allowance_w,
    step_and_floor_w,
    variable_bounds,
    window_lead,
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
    moved: list[float]  # where a window ended with less fatigue or heat than the plan, m
    # (the rest of the ride carried on from there: :func:`carry_on`)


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
#: A window's end SOF or temperature this far (scaled) below the plan's is reported (every
#: drop is carried on through the rest of the ride, :func:`carry_on`).
RESOURCE_TOL = 1e-6


def _held_bounds(trw: Transcription, x_start: np.ndarray, x_end: np.ndarray,
                 soc_headroom: float, settings: OcpSettings) -> tuple[np.ndarray, np.ndarray]:
    """A window's variable bounds: the route's, with its first state fixed and its last held
    (physical values in ``x_start``, ``x_end``: every state the NLP carries): the speed at the
    plan's, the SOF and the motor's temperature at most the plan's, the SOC at least the
    plan's and at most ``soc_headroom`` above it. Held from one side only, a window is never
    made to spend a resource its finer mesh does not need (held exactly it did: fatigue
    through the lifted excess power while coasting, charge by assisting against the brake)."""
    lbx, ubx = variable_bounds(trw, x_start[:3], None, settings.sof_max)
    xs = trw.scaling.state
    lbx[:trw.n_states] = ubx[:trw.n_states] = x_start / xs
    last = trw.node_state_slice(trw.n_intervals)
    held = x_end / xs
    lbx[last.start] = ubx[last.start] = held[0]  # the speed
    lbx[last.start + SOC] = held[SOC]
    ubx[last.start + SOC] = (x_end[SOC] + soc_headroom) / xs[SOC]
    for k in range(1, trw.n_states):  # SOF, and the motor's temperature if carried
        if k != SOC:
            ubx[last.start + k] = min(ubx[last.start + k], held[k])
    return lbx, ubx


def _step_links(tr: Transcription, grades: np.ndarray, win: Window, w: np.ndarray
                ) -> tuple[tuple[float, np.ndarray] | None, tuple[float, float] | None]:
    """With the followable step limit, a window's ties to the plan around it: the rider power
    and collocation grades of the interval before it (its first step's origin, as an MPC
    re-plan's, :meth:`Transcription.parameter_vector`), and the range its last interval's
    power must lie in for the step into the interval after it (W; None where the window
    starts or ends the route, or there is no limit). ``grades``: the refined mesh's at its
    collocation points (N x d)."""
    p = tr.params
    if not window_lead(p):
        return None, None
    before = (None if win.first == 0 else
              (tr.rider_power_w(w, win.first - 1), grades[win.first - 1]))
    if win.end >= tr.n_intervals:
        return before, None
    step, _, grade_step = step_and_floor_w(p, grades[win.end - 1:win.end + 1], tr.scheme.B[1:])
    v0 = float(w[tr.node_state_slice(win.end)][0]) * float(tr.scaling.state[0])
    reach = float(step_allowance_w(p, step[1], grade_step[1], v0))
    p_next = tr.rider_power_w(w, win.end)
    return before, (p_next - reach, p_next + reach)


def _solve_window(tr: Transcription, grades: np.ndarray, win: Window,
                  now: dict[str, np.ndarray], reference: np.ndarray | None,
                  settings: OcpSettings, build: Callable[[int], Transcription]
                  ) -> tuple[dict[str, Any], float]:
    """One window solved primal-dual warm from ``now`` (the refined mesh's w, lam_x, lam_g as
    stitched so far; ``grades``: its collocation points'): IPOPT's raw result on the
    window's NLP and its build time."""
    trw = build(win.n_intervals)
    if tr.control_caps is not None:  # the whole NLP's caps on the window's intervals
        trw = dataclasses.replace(trw, control_caps=tr.control_caps[win.first:win.end])
    node = tr.node_state_slice(win.first)
    w0 = tr.span(now["w"], win.first, win.end)
    lam_x0 = tr.span(now["lam_x"], win.first, win.end)
    lam_x0[:tr.n_states] = 0.0  # the window's start is fixed: no multiplier carried
    lam_g0 = now["lam_g"][tr.n_g * win.first: tr.n_g * win.end]
    xs = tr.scaling.state
    after = _state_entries(tr, SOC, win.end)[0]  # the SOC after the window's last node
    headroom = 1.0 - float(np.max(now["w"][after], initial=0.0)) * xs[SOC]
    lbx, ubx = _held_bounds(trw, now["w"][node] * xs,
                            now["w"][tr.node_state_slice(win.end)] * xs, max(headroom, 0.0),
                            settings)
    step_from, last_power = _step_links(tr, grades, win, now["w"])
    if last_power is not None:  # the step into the plan after the window
        k = trw.block_slice(trw.n_intervals - 1).start
        us0 = float(trw.scaling.control[0])
        lbx[k] = max(lbx[k], last_power[0] / us0)
        ubx[k] = min(ubx[k], last_power[1] / us0)
    lbg, ubg = constraint_bounds(trw)
    par = trw.parameters_on(win.mesh, step_from=step_from,
                            elapsed_s=None if reference is None
                            else reference[win.first:win.end])
    raw = ipopt.run(trw.solver, {"p": par, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg,
                                 "x0": np.clip(w0, lbx, ubx), "lam_x0": lam_x0,
                                 "lam_g0": lam_g0})
    return raw, trw.build_time_s


def _state_entries(tr: Transcription, state: int, first: int) -> tuple[np.ndarray, np.ndarray]:
    """For each interval from ``first`` on (Radau, the windows' scheme): the variables of
    ``state`` at its d collocation points (the last its end node), (n, d), and at its start
    node, (n,); empty from the finish."""
    ns, d = tr.n_states, tr.scheme.degree
    k = np.arange(first, tr.n_intervals)
    points = ns + tr.n_w * k[:, None] + N_CONTROLS + ns * np.arange(d)[None, :] + state
    starts = np.where(k == 0, state, np.roll(points[:, -1], 1))
    if first > 0 and k.size:
        starts[0] = ns + tr.n_w * (first - 1) + N_CONTROLS + ns * (d - 1) + state
    return points, starts


def _entries(matrix: Any) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``entry(rows, cols)``: the entries of a sparse CasADi matrix at broadcast index
    arrays (0 where not stored)."""
    sp = matrix.sparsity()
    n_rows = int(matrix.size1())
    colind = np.asarray(sp.colind())
    cols = np.repeat(np.arange(int(matrix.size2())), np.diff(colind))
    keys = cols.astype(np.int64) * n_rows + np.asarray(sp.row(), dtype=np.int64)  # sorted
    values = np.asarray(matrix.nonzeros(), dtype=float)

    def entry(rows: np.ndarray, columns: np.ndarray) -> np.ndarray:
        want = np.asarray(columns, np.int64) * n_rows + np.asarray(rows, np.int64)
        at = np.clip(np.searchsorted(keys, want), 0, keys.size - 1)
        return np.where(keys[at] == want, values[at], 0.0)

    return entry


def carry_on(tr: Transcription, w: np.ndarray, par: np.ndarray, state: int, first: int,
             change: float) -> None:
    """Ride the rest of the plan from node ``first`` on with ``state`` (SOF or the motor's
    temperature) changed there by ``change`` (scaled), everything else as it is: in place
    in ``w``. Exact for a state whose rate is affine in itself and enters no other state's
    rate (both models' SOF, Eq. 3 and the W' balance; the one-node motor temperature): each
    interval's collocation equations of that state are then linear in it, so the change
    carried through interval k is its start's change times -J_uu^-1 J_u0 of the
    equations' Jacobian (one evaluation of the NLP's, at ``w``)."""
    if first >= tr.n_intervals or change == 0.0:
        return
    _, jac = tr.derivatives["jac_g"](w, par)
    entry = _entries(jac)
    points, starts = _state_entries(tr, state, first)
    ns, d = tr.n_states, tr.scheme.degree
    k = np.arange(first, tr.n_intervals)
    rows = tr.n_g * k[:, None] + ns * np.arange(d)[None, :] + state  # its collocation rows
    J_uu = entry(rows[:, :, None], points[:, None, :])  # (n, d, d)
    J_u0 = entry(rows, starts[:, None])  # (n, d)
    gain = -np.linalg.solve(J_uu, J_u0[:, :, None])[:, :, 0]  # (n, d): per unit start change
    start_change = change * np.concatenate([[1.0], np.cumprod(gain[:-1, -1])])
    w[points] += gain * start_change[:, None]


def solve_in_windows(tr: Transcription, fine: MeshInputs, windows: list[Window],
                     start: dict[str, np.ndarray], bounds: dict[str, np.ndarray],
                     reference: np.ndarray | None, par: np.ndarray, settings: OcpSettings,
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
    ``par``: the whole NLP's parameters on ``fine`` with it; ``build(n)``: a warm-start NLP
    of n intervals. Stops at the first window that fails."""
    now = {k: np.array(start[k], dtype=float) for k in ("w", "lam_x", "lam_g")}
    w, lam_x, lam_g = now["w"], now["lam_x"], now["lam_g"]
    iterations, build_s, solve_s = 0, 0.0, 0.0
    statuses: list[str] = []
    moved: list[float] = []
    success = True
    grades = fine.point_inputs(tr.scheme.degree)[0]  # once for every window's step ties
    for win in windows:
        raw, built_s = _solve_window(tr, grades, win, now, reference, settings, build)
        iterations += raw["iterations"]
        build_s += built_s
        solve_s += raw["solve_time_s"]
        statuses.append(raw["return_status"])
        if not raw["success"]:
            success = False
            break
        held = w[tr.node_state_slice(win.end)].copy()
        end_soc = held[SOC]
        w[:] = tr.with_span(w, win.first, raw["w"], start_too=False)
        lam_x[:] = tr.with_span(lam_x, win.first, raw["lam_x"], start_too=False)
        lam_g[tr.n_g * win.first: tr.n_g * win.end] = raw["lam_g"]
        rise = w[tr.node_state_slice(win.end)][SOC] - end_soc
        w[_state_entries(tr, SOC, win.end)[0]] += rise  # the rest with the charge it saved
        ended = w[tr.node_state_slice(win.end)]
        for state in range(1, tr.n_states):  # less fatigue or heat than the plan had there
            drop = float(held[state] - ended[state])
            if state != SOC and win.end < tr.n_intervals and drop > 0.0:
                carry_on(tr, w, par, state, win.end, -drop)
                if drop > RESOURCE_TOL:
                    moved.append(float(fine.nodes_m[win.end]))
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
              "rest_ridden_again_from_m": moved,
              "ends": "held at the plan's states (the SOC at least the plan's)"}
    return WindowedSolve(raw_out, iterations, build_s, record, success, moved)
